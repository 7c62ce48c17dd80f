"""``tamp check-trajectory FILE`` and ``tamp bench-motion``: the motion layer's commands."""

from __future__ import annotations

import argparse
import json
import sys

from tamp.checks import SEED_MAX, float_flag, int_flag, output_dir, output_file
from tamp.errors import TampInputError


def register(sub: argparse._SubParsersAction) -> None:
    chk = sub.add_parser(
        "check-trajectory",
        help="check exported trajectories (CSV or JSON) against the robot limits, or a whole run with --run DIR",
    )
    chk.add_argument("file", nargs="*", help="exported .csv or .json trajectory file(s)")
    chk.add_argument("--run", metavar="DIR", action="append", default=None,
                     help="check an export folder (manifest.json) as one continuous program; repeatable")
    chk.add_argument("--limits", help="limits JSON (default: the robot config, arm or base by joint names)")
    chk.add_argument("--json", action="store_true", help="print one JSON object per file or run")
    chk.set_defaults(func=_check)

    bench = sub.add_parser("bench-motion", help="random pick and place queries on generated simulator scenes")
    bench.add_argument("--queries", type=int_flag(1, 1_000_000), default=500, help="number of pick and place queries")
    bench.add_argument("--seed", type=int_flag(1, SEED_MAX), default=1,
                       help="seed (>= 1: OMPL treats 0 as 'random') for scenes, queries and OMPL")
    bench.add_argument("--objects", type=int_flag(3, 200), default=12, help="objects per generated scene (3..200)")
    bench.add_argument("--queries-per-scene", type=int_flag(1, 10_000), default=25, help="pick and place queries per scene")
    bench.add_argument("--pairs-per-scene", type=int_flag(0, 10_000), default=10,
                       help="random arm (start, goal) pairs per scene whose straight line collides (planner work)")
    bench.add_argument("--planner", default="RRTConnect")
    bench.add_argument("--time-limit", type=float_flag(0.0, 600.0, lo_open=True), default=1.0,
                       help="planning budget per attempt in seconds, counted as 10,000 validity checks per second (0 < t <= 600)")
    bench.add_argument("--export", type=output_dir, metavar="DIR", help="write every timed arm trajectory in the export formats")
    bench.add_argument("-o", "--output", type=output_file, help="write the JSON summary here (stdout if omitted)")
    bench.set_defaults(func=_bench)


def _check(args: argparse.Namespace) -> int:
    """Check every file and run given; one line per bad one (all are checked), exit 2 if any is bad."""
    from robots.limits import load_limits_json

    if not args.file and not args.run:
        raise TampInputError("check-trajectory: give trajectory files, or --run DIR for an exported run")
    if args.run and args.limits:
        raise TampInputError("--limits applies to single files; --run checks against the robot config")
    limits = load_limits_json(args.limits) if args.limits else None
    results = [_check_file(path, limits, args.json) for path in args.file]
    results += [_check_run(path, args.json) for path in args.run or ()]
    return 0 if all(results) else 2


def _check_file(path: str, limits, as_json: bool) -> bool:
    from tamp.motion.trajectory_file import check_trajectory_file

    try:
        traj, violation = check_trajectory_file(path, limits)
    except TampInputError as exc:
        _report(as_json, {"file": path, "ok": False, "error": str(exc)}, str(exc))
        return False
    out = {"file": path, "ok": violation is None, "samples": len(traj.t), "duration_s": traj.duration}
    if violation is None:
        line = f"{path}: ok, {len(traj.t)} samples, {traj.duration:.3f} s, within all limits, at rest at both ends"
        _report(as_json, out, line, ok=True)
        return True
    out["violation"] = {
        "quantity": violation.quantity, "joint": violation.joint + 1, "joint_name": violation.joint_name,
        "sample": violation.sample, "value": violation.value, "limit": violation.limit,
    }
    _report(as_json, out, f"{path}: {violation.message(0.001)}")
    return False


def _check_run(run_dir: str, as_json: bool) -> bool:
    from tamp.motion.run_check import check_run

    try:
        summary = check_run(run_dir)
    except TampInputError as exc:
        _report(as_json, {"run": run_dir, "ok": False, "error": str(exc)}, str(exc))
        return False
    out = {"run": run_dir, "ok": summary.ok, "arm_motions": summary.arm_motions,
           "base_motions": summary.base_motions, "gripper_events": summary.gripper_events,
           "motion_s": round(summary.motion_seconds, 6),
           "program_s": round(summary.program_seconds, 6)}
    if summary.problem is not None:
        out.update(event=summary.problem.event, error=summary.problem.message)
    _report(as_json, out, summary.line(), ok=summary.ok)
    return summary.ok


def _report(as_json: bool, obj: dict, line: str, ok: bool = False) -> None:
    """A JSON object on stdout with --json; otherwise an ok line on stdout or an ``error:`` line on stderr."""
    if as_json:
        print(json.dumps(obj))
    elif ok:
        print(line)
    else:
        print(f"error: {line}", file=sys.stderr)


def _bench(args: argparse.Namespace) -> int:
    from tamp.bench_motion import run_motion_bench
    from tamp.motion.planning import PLANNERS

    if args.planner not in PLANNERS:
        raise TampInputError(f"--planner {args.planner}: choose one of {', '.join(PLANNERS)}")
    summary = run_motion_bench(
        queries=args.queries, seed=args.seed, objects=args.objects, per_scene=args.queries_per_scene,
        planner=args.planner, time_limit=args.time_limit, export_dir=args.export,
        pairs_per_scene=args.pairs_per_scene,
    )
    from tamp.commands.io import emit_json

    emit_json(summary, args.output)
    return 0
