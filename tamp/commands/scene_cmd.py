"""``tamp scene generate | dataset | validate``."""

from __future__ import annotations

import argparse
import json
import sys

from tamp.atomic_write import write_text_atomic
from tamp.checks import SEED, int_flag, output_file
from tamp.commands.generator_options import add_chain_fraction_argument, chain_fraction_of
from tamp.errors import TampInputError
from tamp.scene import load_scene, save_scene, scene_to_dict

MAX_OBJECTS = 10_000  # a scene file of this size is ~1 MB; the grouping methods are sized for tens to thousands


def register(sub: argparse._SubParsersAction) -> None:
    scene = sub.add_parser("scene", help="generate or validate scene files")
    ssub = scene.add_subparsers(dest="scene_command", required=True, parser_class=type(scene))

    gen = ssub.add_parser("generate", help="one random scene with an exact maximum stack height")
    gen.add_argument("--objects", type=int_flag(1, MAX_OBJECTS), required=True, help="number of objects n")
    gen.add_argument("--max-height", type=int, required=True, help="longest support chain H")
    gen.add_argument("--seed", type=SEED, default=0)
    gen.add_argument("--layout", choices=("abstract", "sim"), default="abstract",
                     help="abstract: the paper's unit tabletop; sim: metres on a real-size table for the simulator")
    gen.add_argument("--yaw", choices=("random", "zero"), default=None,
                     help="--layout sim only: object yaws uniform in [-pi, pi) (random, the default) or all 0")
    add_chain_fraction_argument(gen, "the objects beyond the chain")
    gen.add_argument("-o", "--output", type=output_file, help="scene file to write (stdout if omitted)")
    gen.set_defaults(func=_generate)

    ds = ssub.add_parser("dataset", help="a reproducible train/val/test dataset as JSON lines")
    ds.add_argument("--objects", type=int_flag(1, MAX_OBJECTS), required=True)
    ds.add_argument("--max-height", type=int, required=True)
    ds.add_argument("--split", choices=("train", "val", "test"), default="test")
    ds.add_argument("--count", type=int_flag(1, 1_000_000), default=1000)
    add_chain_fraction_argument(ds, "the objects beyond the chain")
    ds.add_argument("-o", "--output", type=output_file, required=True, help="JSONL file, one scene per line")
    ds.set_defaults(func=_dataset)

    val = ssub.add_parser("validate", help="check a scene file (and a sim layout as view and run would) and summarise it")
    val.add_argument("scene")
    val.set_defaults(func=_validate)


def _check_size(objects: int, height: int) -> None:
    from tamp.catalogue import max_catalogue_height

    limit = max_catalogue_height()
    if not 1 <= height <= limit:
        raise TampInputError(f"--max-height {height}: the catalogue's chains reach 1..{limit}; pick one in that range")
    if objects < height:
        raise TampInputError(f"--objects {objects}: need at least --max-height ({height}) objects")


def _generate(args: argparse.Namespace) -> int:
    from tamp.generator import generate_scene

    _check_size(args.objects, args.max_height)
    fraction = chain_fraction_of(args)
    if args.yaw is not None and args.layout != "sim":
        raise TampInputError(f"--yaw {args.yaw}: only --layout sim scenes have yaws; add --layout sim or drop --yaw")
    if args.layout == "sim":
        from scenes.layout_sim import DEFAULT_YAW, generate_sim_scene

        scene = generate_sim_scene(args.objects, args.max_height, args.seed, chain_fraction=fraction,
                                   yaw=args.yaw or DEFAULT_YAW)
    else:
        scene = generate_scene(args.objects, args.max_height, args.seed, chain_fraction=fraction)
    if args.output:
        save_scene(scene, args.output)
    else:
        sys.stdout.write(json.dumps(scene_to_dict(scene)) + "\n")
    return 0


def _dataset(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from tamp.generator import dataset

    _check_size(args.objects, args.max_height)
    fraction = chain_fraction_of(args)
    scenes = dataset(args.split, args.objects, args.max_height, args.count, chain_fraction=fraction)
    lines = [json.dumps(scene_to_dict(s)) for s in tqdm(scenes, total=args.count, desc="scenes", file=sys.stderr)]
    write_text_atomic(args.output, "\n".join(lines) + "\n")
    return 0


def _validate(args: argparse.Namespace) -> int:
    from tamp.dag import longest_chain
    from tamp.relations import get_relations

    scene = load_scene(args.scene)
    sim = scene.layout.get("kind") == "sim"
    if sim:  # what `tamp view` and `tamp run` need: geometry for every category, footprints on the table
        from scenes.sim_validation import validate_sim_scene

        validate_sim_scene(scene, args.scene)
    rel = get_relations(scene, "rules")
    cats = sorted({o.category for o in scene.objects})
    print(f"{args.scene}: ok, {scene.m} objects, {len(cats)} categories, max stack height {longest_chain(rel.support)}"
          + (", simulator layout ok" if sim else ""))
    return 0
