"""relax's decision time (wall and CPU, one thread) and its distance from the best cheap bound.

Usage: python scripts/relax_timing.py --objects 30 50 100 200 --max-height 8 --scenes 20 \
    -o out/relax_timing.json

For each setting: the first ``--scenes`` test scenes, ``relax`` with default options after one
warm-up call; wall time (perf_counter, what ``decision_time_s`` reports, inflated by a loaded
machine) and CPU time of this process (process_time, closer to one quiet core) per decision,
median and p95; the assignments charged to the budget and really solved (means); the mean certified gap (T - bound) / T to the relaxation's own bound
(``info.gap``) and to the best cheap bound (with the Lagrangian bound of tamp.grouping.bounds,
computed outside the timing). Writes JSON atomically and prints a
markdown table.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any

import numpy as np
from tqdm import tqdm

from tamp.atomic_write import write_json_atomic
from tamp.grouping import solve_problem
from tamp.grouping.bounds import plan_time_bound
from tamp.policy.scene_pool import problems_for


def time_setting(n: int, h: int, scenes: int) -> dict[str, Any]:
    """Per-scene wall / CPU decision times and gaps of relax on one setting."""
    problems = problems_for("test", n, h, scenes)
    solve_problem(problems[0], "relax")  # warm-up: imports, caches
    rows = []
    for index, problem in enumerate(problems):
        cpu = time.process_time()
        plan = solve_problem(problem, "relax", seed=index)
        cpu = time.process_time() - cpu
        bound = min(max(plan.info["bound_s"], plan_time_bound(problem)), plan.plan_time_s)  # round-off only
        rows.append({"wall_s": plan.decision_time_s, "cpu_s": cpu, "gap": plan.info["gap"],
                     "gap_best_bound": (plan.plan_time_s - bound) / plan.plan_time_s, "assignments": plan.info["assignments"],
                     "solved": plan.info["solved"]})
    return {"rows": rows}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, nargs="+", default=[30, 50, 100, 200])
    parser.add_argument("--max-height", type=int, nargs="+", default=[8])
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("-o", "--out")
    args = parser.parse_args(argv)
    if args.scenes < 1 or min(args.objects) < max(args.max_height) or not all(1 <= h <= 8 for h in args.max_height):
        print("error: need --scenes >= 1, heights in 1..8 and --objects >= the largest height", file=sys.stderr)
        return 2
    results: dict[str, Any] = {"load_average": os.getloadavg()[0], "settings": {}}
    for n, h in tqdm([(n, h) for n in args.objects for h in args.max_height], desc="relax timing", file=sys.stderr):
        results["settings"][f"{n}x{h}"] = time_setting(n, h, args.scenes)
    results["load_average_end"] = os.getloadavg()[0]
    if args.out:
        write_json_atomic(args.out, results)
    print(f"load average {results['load_average']:.1f} at the start, {results['load_average_end']:.1f} at the end\n")
    print("| n x H | scenes | wall median (ms) | wall p95 (ms) | CPU median (ms) | CPU p95 (ms) | assignments (mean) "
          "| solved (mean) | gap to own bound | gap to best bound |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for key, value in results["settings"].items():
        rows = value["rows"]
        wall = np.array([r["wall_s"] for r in rows]) * 1000
        cpu = np.array([r["cpu_s"] for r in rows]) * 1000
        print(f"| {key} | {len(rows)} | {np.median(wall):.1f} | {np.percentile(wall, 95):.1f} | {np.median(cpu):.1f} "
              f"| {np.percentile(cpu, 95):.1f} | {np.mean([r['assignments'] for r in rows]):.1f} "
              f"| {np.mean([r['solved'] for r in rows]):.1f} "
              f"| {100 * np.mean([r['gap'] for r in rows]):.2f} % | {100 * np.mean([r['gap_best_bound'] for r in rows]):.2f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
