"""Where a ``tamp run``'s wall time goes: cProfile one run and sum it into planning, IK, collision,
physics, timing and the rest.

    python scripts/profile_run.py s15.json --method hrl [--prof out.prof] [--json out.json]

Buckets are cumulative times of the functions that do each kind of work, so they overlap where one
calls the other (IK calls the collision check on its solutions, OMPL planning calls it on every
state): "collision" is also inside "IK" and "planning"; "physics" is PyBullet's stepSimulation
only. Times are CPU seconds of this process (``time.process_time``), so other jobs on a shared
machine do not inflate them; cProfile slows Python-heavy parts more than C calls, so the shares
are indicative; the un-profiled wall time is in the run's report (``wall.total_s``).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time

# bucket -> (file suffix, function name) of the entry points whose cumulative time it sums
BUCKETS: dict[str, tuple[tuple[str, str], ...]] = {
    "grouping + task plan": (("tamp/execution/runner.py", "_plan_with_relations"),),
    "IK (incl. its collision checks)": (("robots/ik.py", "solve_ik"),),
    "OMPL + Cartesian planning (incl. collision)": (("tamp/motion/planning.py", "plan_joint_path"),
                                                    ("tamp/motion/planning.py", "plan_base_path"),
                                                    ("tamp/motion/cartesian.py", "cartesian_path")),
    "trajectory timing (incl. blend re-checks)": (("tamp/motion/timing.py", "time_blended"),
                                                  ("tamp/motion/timing.py", "time_stop_at_waypoints")),
    "collision queries (inside the above)": (("tamp/motion/world_adapter.py", "is_collision_free"),
                                             ("tamp/motion/collision.py", "__call__")),
    "physics (stepSimulation)": (("~", "<built-in method pybullet.stepSimulation>"),),
}


def buckets(stats: pstats.Stats) -> dict[str, float]:
    """Seconds per bucket (cumulative time of its entry points; recursion counted once)."""
    out = dict.fromkeys(BUCKETS, 0.0)
    for (path, _line, name), (_cc, _nc, _tt, ct, _callers) in stats.stats.items():
        for bucket, entries in BUCKETS.items():
            if any(path.endswith(suffix) and name == fn for suffix, fn in entries):
                out[bucket] += ct
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--method", default="hrl")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--prof", help="also write the raw cProfile stats here")
    ap.add_argument("--json", help="write the buckets and the run's totals here")
    args = ap.parse_args(argv)
    from tamp.errors import TampInputError
    from tamp.execution.runner import RunOptions, execute_scene
    from tamp.scene import load_scene

    try:
        scene = load_scene(args.scene)
    except TampInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    prof = cProfile.Profile(time.process_time)
    t0 = time.process_time()
    prof.enable()
    report = execute_scene(scene, RunOptions(method=args.method, seed=args.seed, progress=False), source=args.scene)
    prof.disable()
    cpu = time.process_time() - t0
    if args.prof:
        prof.dump_stats(args.prof)
    stats = pstats.Stats(prof)
    b = buckets(stats)
    print(f"{args.scene} {args.method}: {'success' if report.success else 'FAILED'}, executed "
          f"{report.executed_total_s:.1f} s, profiled CPU {cpu:.1f} s")
    for k, v in b.items():
        print(f"  {k:45s} {v:7.1f} s  {100 * v / cpu:5.1f} %")
    if args.json:
        from tamp.atomic_write import write_json_atomic

        write_json_atomic(args.json, {"scene": args.scene, "method": args.method, "success": report.success,
                                      "executed_s": report.executed_total_s, "profiled_cpu_s": cpu, "buckets": b})
    return 0


if __name__ == "__main__":
    sys.exit(main())
