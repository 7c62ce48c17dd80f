"""``tamp run scene.json [--method M] [--seed S] [--report R] [--export DIR] [--gif G] [--gantt P] [--gui]``.

Executes a sim-layout scene end to end (grouping, task plan, motion planning and timing, PyBullet
execution with physics checks) and prints a summary. Exit 0: every action and check succeeded;
1: the execution failed (the report says which action, which object, why); 2: bad input.
Before the lead registers it in tamp/cli.py it also runs as ``python -m tamp.commands.run_cmd``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from tamp.checks import SEED, check_display, float_flag, output_dir, output_file
from tamp.commands.time_model_option import add_time_model_argument, apply_time_model
from tamp.errors import TampInputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="execute a sim-layout scene in PyBullet and report planned vs executed time")
    add_arguments(p)
    p.set_defaults(func=_run)


def add_arguments(p: argparse.ArgumentParser) -> None:
    from tamp.grouping import DEFAULT_METHOD, METHOD_MODULES

    p.add_argument("scene", help="a tamp-scene/1 file with a sim layout (tamp scene generate ... --layout sim)")
    p.add_argument("--method", default=DEFAULT_METHOD, help=f"grouping method: one of {', '.join(METHOD_MODULES)} (default {DEFAULT_METHOD})")
    p.add_argument("--seed", type=SEED, default=0, help="seed for the grouping method and the motion planner")
    p.add_argument("--planner", default="RRTConnect", help="OMPL planner for arm and base motions")
    p.add_argument("--time-limit", type=float_flag(0.0, 600.0, lo_open=True), default=1.0,
                   help="planning budget per attempt in seconds, counted as 10,000 validity checks per second so results do not depend on the load (0 < t <= 600)")
    p.add_argument("--report", type=output_file, help="write the ExecutionReport JSON here (atomically)")
    p.add_argument("--export", type=output_dir, metavar="DIR",
                   help="write every trajectory (JSON + 1 kHz CSV) and the event list here (a new or empty "
                   "folder, or an earlier export, which is replaced whole)")
    p.add_argument("--gif", type=output_file, help="write a low-frame-rate headless rendering of the run here")
    p.add_argument("--gantt", type=output_file, metavar="PNG",
                   help="write a Gantt chart of the executed steps (base / arm / gripper / settle lanes) "
                   "beside the planned time model here")
    p.add_argument("--gui", action="store_true", help="open the PyBullet window while executing")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_time_model_argument(p)


def _check_args(args: argparse.Namespace) -> None:
    from tamp.grouping import available_methods
    from tamp.motion.planning import PLANNERS

    if args.method not in available_methods():
        raise TampInputError(f"--method {args.method!r}: use one of {', '.join(available_methods())}")
    if args.planner not in PLANNERS:
        raise TampInputError(f"--planner {args.planner!r}: use one of {', '.join(PLANNERS)}")
    if args.gui:
        check_display("drop --gui (the run is headless by default; --gif writes a rendering)")
    if args.gantt:
        from tamp.execution.gantt import check_gantt_path

        check_gantt_path(args.gantt)


def _run(args: argparse.Namespace) -> int:
    from tamp.execution.report import save_report
    from tamp.execution.runner import RunOptions, execute_scene
    from tamp.scene import load_scene

    _check_args(args)
    scene, model = apply_time_model(args, load_scene(args.scene))
    options = RunOptions(method=args.method, seed=args.seed, planner=args.planner, time_limit=args.time_limit,
                         export_dir=args.export, gif_path=args.gif, gui=args.gui, progress=not args.quiet)
    report = execute_scene(scene, options, source=args.scene)
    if model is not None:
        report = model.replan_report(scene, report)
    if args.report:
        save_report(report, args.report)
    if args.gantt:
        from tamp.execution.gantt import save_gantt

        save_gantt(report, args.gantt)
    _print_summary(report)
    return 0 if report.success else 1


def _print_summary(report) -> None:
    for a in report.actions:
        state = "ok" if a.success else ("re-planned" if a.replanned else ("FAILED" if a.executed else "not run"))
        print(f"  [{a.index:>2}] {a.kind:<11} {' '.join(a.objects):<36} planned {a.planned_s:6.2f} s  "
              f"executed {a.executed_s:6.2f} s  {state}")
    ratio = report.ratio
    print(f"planned {report.planned_total_s:.2f} s, executed {report.executed_total_s:.2f} s"
          + (f" (x{ratio:.2f} of the executed actions' plan)" if ratio is not None else "")
          + f", {len(report.groups)} stacks, method {report.method}, seed {report.seed}")
    for r in report.replans:
        print(f"re-plan after action {r.action_index} ({r.trigger}, {r.remedy}, {r.cost_s:.2f} s): {r.detail}")
    for f in report.failures:
        print(f"failure: {f.message()}", file=sys.stderr)
    print("success" if report.success else "execution FAILED")


def main(argv: Sequence[str] | None = None) -> int:
    """Stand-alone entry point: ``python -m tamp.commands.run_cmd scene.json ...`` (same exit codes)."""
    parser = argparse.ArgumentParser(prog="tamp run", description=__doc__)
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return _run(args)
    except TampInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
