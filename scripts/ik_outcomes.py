"""How a ``tamp run``'s IK calls end: calls and wall seconds of ``robots.ik.solve_ik`` per outcome
(solved, or ``IKFailure.reason``: out_of_reach, no_convergence, collision), and the descents the
solved calls took.

    python scripts/ik_outcomes.py s15.json --method exact [--seed 0]

Measured: n15 H5 seed 10678 ``exact``, 385 calls that did not converge (4.6 s) before the IK refused
wrists the elbow cannot reach (robots.wrist_reach), 21 (0.3 s) after (BENCHMARKS.md, eighteenth session).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

from profile_run import _entry_point, _import_run, load_probe_scene, probe_parser, timed_run


@contextmanager
def ik_outcomes() -> Iterator[dict[str, list]]:
    """While active, [calls, wall seconds, descents] of every binding of ``robots.ik.solve_ik`` per
    outcome ('solved' or the IKFailure's reason; descents counted for 'solved' only); the original
    bindings are put back on exit."""
    from robots.ik import IKFailure

    out: dict[str, list] = {}

    def counted(fn):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                sol = fn(*args, **kwargs)
            except IKFailure as exc:
                row = out.setdefault(exc.reason, [0, 0.0, 0])
                row[0], row[1] = row[0] + 1, row[1] + time.perf_counter() - t0
                raise
            row = out.setdefault("solved", [0, 0.0, 0])
            row[0], row[1], row[2] = row[0] + 1, row[1] + time.perf_counter() - t0, row[2] + sol.attempts
            return sol
        return wrapper

    patched = [(owner, attr, getattr(owner, attr)) for owner, attr in _entry_point("robots/ik.py", "solve_ik")]
    try:
        for owner, attr, fn in patched:
            setattr(owner, attr, counted(fn))
        yield out
    finally:
        for owner, attr, fn in reversed(patched):
            setattr(owner, attr, fn)


def main(argv=None) -> int:
    args = probe_parser(__doc__).parse_args(argv)
    scene = load_probe_scene(args.scene)
    if scene is None:
        return 2
    _import_run()
    with ik_outcomes() as outcomes:
        report, wall = timed_run(scene, args)
    print(f"{args.scene} {args.method}: {'success' if report.success else 'FAILED'}, executed "
          f"{report.executed_total_s:.3f} s, wall {wall:.1f} s")
    for outcome, (calls, seconds, descents) in sorted(outcomes.items()):
        extra = f", {descents} descents" if outcome == "solved" else ""
        print(f"  {outcome:15s} {calls:6d} calls {seconds:7.2f} s{extra}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
