"""Where a ``tamp run``'s wall time goes: cProfile one run and sum it into planning, IK, collision,
physics, timing and the rest; or, with ``--wall``, time the same entry points with a wall clock
and no profiler.

    python scripts/profile_run.py s15.json --method hrl [--prof out.prof] [--json out.json]
    python scripts/profile_run.py s15.json --method hrl --wall [--json out.json]

Buckets are cumulative times of the functions that do each kind of work, so they overlap where one
calls the other (IK calls the collision check on its solutions, OMPL planning calls it on every
state): "collision" is also inside "IK" and "planning"; "physics" is PyBullet's stepSimulation
only. Times are CPU seconds of this process (``time.process_time``), so other jobs on a shared
machine do not inflate them; cProfile slows Python-heavy parts more than C calls, so the shares
are indicative; the un-profiled wall time is in the run's report (``wall.total_s``). ``--wall``
wraps each entry point (every module's and class's binding of it) with ``time.perf_counter``,
counting a bucket's outermost calls only: cProfile put IK at 33 % of a 15-object run's CPU, the
wall clock at 11 % (n15_h5_s10660 ``hrl``, BENCHMARKS.md, thirteenth session).
"""

from __future__ import annotations

import argparse
import cProfile
import importlib
import pstats
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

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


def _entry_point(path: str, name: str) -> list[tuple[object, str]]:
    """The (owner, attribute) bindings of one BUCKETS entry: the module function or the method of
    a class of that file, and every loaded module that imported the function by name."""
    if path == "~":
        module, attr = name.strip("<>").split()[-1].rsplit(".", 1)  # "<built-in method pybullet.stepSimulation>"
        owner = importlib.import_module(module)
        return [(owner, attr)]
    module = importlib.import_module(path.removesuffix(".py").replace("/", "."))
    if callable(module.__dict__.get(name)):
        fn = module.__dict__[name]
        return [(m, a) for m in list(sys.modules.values()) if m is not None
                for a, v in list(getattr(m, "__dict__", {}).items()) if v is fn]
    classes = [c for c in vars(module).values() if isinstance(c, type) and c.__module__ == module.__name__
               and name in vars(c)]
    if not classes:
        raise LookupError(f"{path} defines no {name}()")
    return [(c, name) for c in classes]


@contextmanager
def wall_buckets() -> Iterator[dict[str, list[float]]]:
    """While active, [seconds, calls] per bucket of BUCKETS by the wall clock (a bucket's outermost
    calls only); the original functions are put back on exit."""
    out: dict[str, list[float]] = {b: [0.0, 0] for b in BUCKETS}
    depth = dict.fromkeys(BUCKETS, 0)
    patched: list[tuple[object, str, Callable]] = []

    def timed(bucket: str, fn: Callable) -> Callable:
        def wrapper(*args, **kwargs):
            depth[bucket] += 1
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                depth[bucket] -= 1
                if depth[bucket] == 0:
                    out[bucket][0] += time.perf_counter() - t0
                    out[bucket][1] += 1
        return wrapper

    try:
        for bucket, entries in BUCKETS.items():
            for path, name in entries:
                for owner, attr in _entry_point(path, name):
                    fn = getattr(owner, attr)
                    patched.append((owner, attr, fn))
                    setattr(owner, attr, timed(bucket, fn))
        yield out
    finally:
        for owner, attr, fn in reversed(patched):
            setattr(owner, attr, fn)


def _import_run() -> None:
    """Import everything a run imports, so that wall_buckets finds every binding of its entry points."""
    import tamp.execution.runner  # noqa: F401
    import tamp.skills  # noqa: F401


def probe_parser(description: str) -> argparse.ArgumentParser:
    """The arguments every run probe takes (this script, ik_outcomes.py, awake_steps.py): a scene
    file, ``--method`` and ``--seed``."""
    ap = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--method", default="hrl")
    ap.add_argument("--seed", type=int, default=0)
    return ap


def load_probe_scene(path: str):
    """The scene file at ``path``, or None after printing its one ``error:`` line."""
    from tamp.errors import TampInputError
    from tamp.scene import load_scene

    try:
        return load_scene(path)
    except TampInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return None


def timed_run(scene, args: argparse.Namespace):
    """(report, wall seconds) of the run a probe's ``args`` ask for, without a progress bar."""
    from tamp.execution.runner import RunOptions, execute_scene

    t0 = time.perf_counter()
    report = execute_scene(scene, RunOptions(method=args.method, seed=args.seed, progress=False), source=args.scene)
    return report, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = probe_parser(__doc__)
    ap.add_argument("--prof", help="also write the raw cProfile stats here")
    ap.add_argument("--json", help="write the buckets and the run's totals here")
    ap.add_argument("--wall", action="store_true", help="wall-clock buckets without cProfile (--prof ignored)")
    args = ap.parse_args(argv)
    from tamp.execution.runner import RunOptions, execute_scene

    scene = load_probe_scene(args.scene)
    if scene is None:
        return 2
    if args.wall:
        return _wall_run(scene, args)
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


def _wall_run(scene, args) -> int:
    _import_run()
    with wall_buckets() as b:
        report, wall = timed_run(scene, args)
    print(f"{args.scene} {args.method}: {'success' if report.success else 'FAILED'}, executed "
          f"{report.executed_total_s:.1f} s, wall {wall:.1f} s")
    for k, (v, n) in b.items():
        print(f"  {k:45s} {v:7.1f} s  {100 * v / wall:5.1f} %  ({n} calls)")
    if args.json:
        from tamp.atomic_write import write_json_atomic

        write_json_atomic(args.json, {"scene": args.scene, "method": args.method, "success": report.success,
                                      "executed_s": report.executed_total_s, "wall_s": wall,
                                      "buckets": {k: v for k, (v, _) in b.items()}})
    return 0


if __name__ == "__main__":
    sys.exit(main())
