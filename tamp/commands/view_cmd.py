"""``tamp view SCENE [--gui] [--png OUT]``: look at a simulator scene (table, objects, cabinet, robot)."""

from __future__ import annotations

import argparse
import sys
import time

from tamp.checks import check_display, float_flag, output_file
from tamp.errors import TampInputError
from tamp.scene import load_scene

MAX_SETTLE_S = 60.0  # 60 000 physics steps: about a minute of compute


def register(sub: argparse._SubParsersAction) -> None:
    view = sub.add_parser("view", help="show a simulator scene in the PyBullet GUI or render it to a PNG")
    view.add_argument("scene", help="tamp-scene/1 file with a 'sim' layout (tamp scene generate ... --layout sim)")
    view.add_argument("--gui", action="store_true", help="open the PyBullet window (the default without --png)")
    view.add_argument("--png", type=output_file, metavar="OUT", help="render headless (TinyRenderer) to this PNG instead")
    view.add_argument("--size", default="1280x480", help="PNG size WIDTHxHEIGHT (default 1280x480: overview | table)")
    view.add_argument("--settle", type=float_flag(0.0, MAX_SETTLE_S), default=0.0,
                      help=f"simulate this many seconds first (0..{MAX_SETTLE_S:g})")
    view.set_defaults(func=_view)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise TampInputError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 960x600") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise TampInputError(f"--size {text!r}: width and height must be 16..4096 pixels")
    return w, h


def _view(args: argparse.Namespace) -> int:
    from scenes.sim_validation import validate_sim_scene
    from scenes.world import World
    from scenes.world_physics import settle

    if args.png and args.gui:
        raise TampInputError("--gui and --png: pick one (a window, or a headless PNG)")
    scene = load_scene(args.scene)
    if args.png:
        from scenes.world_render import overview_image, save_png

        width, height = _size(args.size)
        with World(scene, source=args.scene) as world:
            settle(world, args.settle)
            save_png(overview_image(world, width, height), args.png)
        print(f"wrote {args.png} ({width}x{height}, {scene.m} objects)")
        return 0
    from robots.bullet import pb

    validate_sim_scene(scene, args.scene)  # bad input before a window opens
    check_display("render headless instead: tamp view SCENE --png out.png")
    world = World(scene, gui=True, source=args.scene)
    try:
        from scenes.world_render import overview_camera

        cam = overview_camera(world)
        pb.resetDebugVisualizerCamera(cam["distance"], cam["yaw"], cam["pitch"], cam["target"], physicsClientId=world.client)
        print("close the PyBullet window (or press Ctrl+C) to quit", file=sys.stderr)
        while pb.isConnected(world.client):
            world.step(16)
            time.sleep(0.016)
    except pb.error:
        pass  # the window was closed
    finally:
        world.close()
    return 0
