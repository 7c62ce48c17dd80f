"""``tamp export RUN_DIR -o OUT``: re-time an exported run for a cautious first run on the robot."""

from __future__ import annotations

import argparse
import json
import sys

from tamp.checks import float_flag, output_dir

SCALE = float_flag(0.0, 1.0, lo_open=True)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export",
        help="re-time an exported run at scaled limits and write it as CSV, JSON or a ROS 2 bag (docs/real_robot.md)",
    )
    p.add_argument("run", metavar="RUN_DIR", help="folder written by `tamp run --export`")
    p.add_argument("-o", "--output", required=True, metavar="OUT", type=output_dir,
                   help="folder to write (must not exist): an export folder, or the bag folder for ros2-bag")
    p.add_argument("--format", default="csv", choices=("csv", "json", "ros2-bag"),
                   help="csv / json: an export folder with manifest.json; ros2-bag: a rosbag2 folder")
    p.add_argument("--speed-scale", type=SCALE, default=1.0, metavar="S",
                   help="velocity limits x S, in (0, 1] (MoveIt's max_velocity_scaling_factor)")
    p.add_argument("--accel-scale", type=SCALE, default=None, metavar="A",
                   help="acceleration limits x A and jerk x A^1.5, in (0, 1]; default S^2 (the same motion, 1/S slower)")
    p.add_argument("--bag-storage", default=None, choices=("sqlite3", "mcap"),
                   help="rosbag2 storage plugin for --format ros2-bag (default sqlite3)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_export)


def _export(args: argparse.Namespace) -> int:
    from tamp.errors import TampInputError
    from tamp.motion.handoff import export_run

    if args.bag_storage is not None and args.format != "ros2-bag":
        raise TampInputError(f"--bag-storage {args.bag_storage}: only with --format ros2-bag (this export is "
                             f"{args.format}); add --format ros2-bag or drop --bag-storage")
    result = export_run(args.run, args.output, args.format, args.speed_scale, args.accel_scale,
                        args.bag_storage or "sqlite3")
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    ratio = result.seconds_after / result.seconds_before if result.seconds_before else 1.0
    print(f"{result.out}: {result.format}, {result.motions} motions at speed x{result.speed_scale:g}, "
          f"acceleration x{result.accel_scale:g}: {result.seconds_before:.3f} s -> {result.seconds_after:.3f} s "
          f"of motion (x{ratio:.2f}); {result.stop_fallbacks} "
          "blends re-timed with stops; passes `tamp check-trajectory --run`", file=sys.stdout)
    return 0
