"""``tamp view --png`` writes a real image of table, objects, cabinet and robot; bad input exits 2."""

import argparse

import imageio.v3 as iio
import numpy as np
import pytest

from scenes.layout_sim import generate_sim_scene
from scenes.world_static import CABINET_COLOR, TABLE_COLOR
from tamp.commands import view_cmd
from tamp.errors import TampInputError
from tamp.generator import generate_scene
from tamp.scene import save_scene


def _run(argv):
    parser = argparse.ArgumentParser(prog="tamp")
    sub = parser.add_subparsers(dest="command", required=True)
    view_cmd.register(sub)
    args = parser.parse_args(argv)
    return args.func(args)


def _has_colour(img, rgba, tol=40):
    """Some pixels near a base colour (shading darkens it, so compare against a range)."""
    target = np.array(rgba[:3]) * 255
    dist = np.abs(img[:, :, :3].astype(float) - target * np.linspace(0.6, 1.0, 5)[:, None, None, None]).max(axis=-1)
    return bool((dist < tol).any())


def test_png_is_a_real_rendering(tmp_path):
    scene_path = save_scene(generate_sim_scene(15, 6, 0), tmp_path / "s.json")
    out = tmp_path / "view.png"
    assert _run(["view", str(scene_path), "--png", str(out), "--size", "640x240"]) == 0
    img = iio.imread(out)
    assert img.shape[:2] == (240, 640)
    assert img.std() > 10  # not a blank frame
    assert _has_colour(img, TABLE_COLOR) and _has_colour(img, CABINET_COLOR)
    assert _has_colour(img, (0.25, 0.28, 0.33, 1))  # the robot's deck
    assert not list(tmp_path.glob(".view.png.*"))  # written atomically, no temp file left


def test_abstract_scene_is_refused(tmp_path):
    path = save_scene(generate_scene(10, 3, 0), tmp_path / "a.json")
    with pytest.raises(TampInputError, match="--layout sim"):
        _run(["view", str(path), "--png", str(tmp_path / "x.png")])


@pytest.mark.parametrize(("extra", "message"), [(["--size", "big"], "WIDTHxHEIGHT"), (["--gui"], "pick one")])
def test_bad_options(tmp_path, extra, message):
    path = save_scene(generate_sim_scene(6, 3, 1), tmp_path / "s.json")
    with pytest.raises(TampInputError, match=message):
        _run(["view", str(path), "--png", str(tmp_path / "x.png"), *extra])
