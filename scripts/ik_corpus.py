"""Record every IK descent of a ``tamp run`` and replay the recording against the current IK.

    PYTHONPATH=<old tree> python scripts/ik_corpus.py record ik.pkl scene.json --method hrl
    PYTHONPATH=<new tree> python scripts/ik_corpus.py replay ik.pkl

``record`` wraps ``robots.ik._solve_once`` during one run and pickles each call's inputs and
result; ``replay`` runs the current ``_solve_once`` on the same inputs and prints the CPU time,
how many calls converge the same way as recorded, and the largest joint difference among the
converged ones (the check behind the IK speed-up in BENCHMARKS.md).
"""

from __future__ import annotations

import pickle
import sys
import time

import numpy as np

POSITION_TOL, ORIENTATION_TOL = 5e-4, 5e-3  # robots.ik.solve_ik's defaults


def record(out: str, run_args: list[str]) -> int:
    import robots.ik as ik
    from tamp.commands.run_cmd import main

    calls = []
    original = ik._solve_once

    def recording(q0, target, limits, **kw):
        result = original(q0, target, limits, **kw)
        calls.append((np.array(q0, dtype=float), np.array(target, dtype=float), kw,
                      (np.array(result[0]), float(result[1]), float(result[2]))))
        return result

    ik._solve_once = recording
    try:
        rc = main(run_args)
    finally:
        ik._solve_once = original
        with open(out, "wb") as fh:
            pickle.dump(calls, fh)
    print(f"recorded {len(calls)} IK descents to {out} (run exit {rc})", file=sys.stderr)
    return 0


def _converged(pe: float, oe: float) -> bool:
    return pe < POSITION_TOL and oe < ORIENTATION_TOL


def replay(path: str) -> int:
    import robots.ik as ik
    from robots.config import arm_limits

    with open(path, "rb") as fh:
        calls = pickle.load(fh)
    limits = arm_limits()
    t0 = time.process_time()
    results = [ik._solve_once(q0, target, limits, **kw) for q0, target, kw, _ in calls]
    cpu = time.process_time() - t0
    same = sum(_converged(r[1], r[2]) == _converged(c[3][1], c[3][2]) for r, c in zip(results, calls, strict=True))
    diffs = [float(np.abs(r[0] - c[3][0]).max()) for r, c in zip(results, calls, strict=True)
             if _converged(r[1], r[2]) and _converged(c[3][1], c[3][2])]
    print(f"{len(calls)} descents in {cpu:.2f} CPU s; same convergence {same}/{len(calls)}; "
          f"largest joint difference among converged {max(diffs, default=0.0):.1e} rad")
    return 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) >= 3 and argv[0] == "record":
        return record(argv[1], argv[2:])
    if len(argv) == 2 and argv[0] == "replay":
        return replay(argv[1])
    print("error: usage: ik_corpus.py record OUT.pkl SCENE [tamp run options] | ik_corpus.py replay IN.pkl",
          file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
