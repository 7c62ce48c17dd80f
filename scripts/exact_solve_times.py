"""Exact solver's solve-time distribution and the aco / heuristic gaps to it, per (n, H) setting.

Usage: python scripts/exact_solve_times.py --objects 30 40 50 --max-height 6 7 8 --scenes 20 \
    -o out/exact_solve_times.json

For each setting it solves the first ``--scenes`` scenes of the test split with ``exact``
(``--time-limit`` s, one worker), ``aco`` (default options) and ``heuristic``, and reports the
exact solve time (median, p95, max), the share proven optimal within the limit, and each
method's gap to the exact plan time ((T - T_exact) / T_exact). Writes JSON atomically and prints
a markdown table.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np
from tqdm import tqdm

from tamp.atomic_write import write_json_atomic
from tamp.generator import dataset
from tamp.grouping import GroupingProblem, solve_problem
from tamp.grouping.bounds import lower_bounds
from tamp.relations import get_relations


def solve_scene(scene: Any, time_limit: float, seed: int) -> dict[str, Any]:
    """Exact, aco and heuristic on one scene, plus the cheap bounds."""
    problem = GroupingProblem(scene, get_relations(scene))
    exact = solve_problem(problem, "exact", seed=seed, options={"time_limit_s": time_limit})
    aco = solve_problem(problem, "aco", seed=seed)
    heuristic = solve_problem(problem, "heuristic", seed=seed)
    bounds = lower_bounds(problem)
    return {
        "scene": scene.name,
        "exact_s": exact.plan_time_s,
        "exact_groups": exact.n_groups,
        "exact_optimal": exact.info["optimal"],
        "exact_status": exact.info["status"],
        "exact_gap": exact.info["gap"],
        "exact_solve_time_s": exact.info["solve_time_s"],
        "exact_decision_time_s": exact.decision_time_s,
        "aco_s": aco.plan_time_s,
        "aco_groups": aco.n_groups,
        "aco_decision_time_s": aco.decision_time_s,
        "heuristic_s": heuristic.plan_time_s,
        "heuristic_groups": heuristic.n_groups,
        "bound_groups": bounds.n_groups,
        "bound_time_s": bounds.plan_time_s,
    }


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Distribution of exact solve times and the gaps of aco / heuristic to exact."""
    solve = np.array([r["exact_solve_time_s"] for r in rows])
    exact = np.array([r["exact_s"] for r in rows])
    aco_gap = np.array([r["aco_s"] for r in rows]) / exact - 1
    heur_gap = np.array([r["heuristic_s"] for r in rows]) / exact - 1
    bound_gap = 1 - np.array([r["bound_time_s"] for r in rows]) / exact
    return {
        "scenes": len(rows),
        "exact_solve_time_median_s": float(np.median(solve)),
        "exact_solve_time_p95_s": float(np.percentile(solve, 95)),
        "exact_solve_time_max_s": float(solve.max()),
        "share_proven_optimal": float(np.mean([r["exact_optimal"] for r in rows])),
        "exact_gap_max": float(max(r["exact_gap"] for r in rows)),
        "exact_n_groups_mean": float(np.mean([r["exact_groups"] for r in rows])),
        "exact_time_mean_s": float(exact.mean()),
        "aco_gap_mean": float(aco_gap.mean()),
        "aco_gap_max": float(aco_gap.max()),
        "aco_decision_time_median_s": float(np.median([r["aco_decision_time_s"] for r in rows])),
        "heuristic_gap_mean": float(heur_gap.mean()),
        "heuristic_gap_max": float(heur_gap.max()),
        "cheap_bound_gap_mean": float(bound_gap.mean()),
    }


def markdown(settings: list[dict[str, Any]], time_limit: float) -> str:
    lines = [
        f"| n | H | scenes | exact solve median [s] | p95 [s] | max [s] | proven optimal in {time_limit:g} s | "
        "aco gap mean / max | aco time median [s] | heuristic gap mean / max | cheap bound gap mean |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in settings:
        lines.append(
            f"| {s['n']} | {s['H']} | {s['scenes']} | {s['exact_solve_time_median_s']:.3f} | {s['exact_solve_time_p95_s']:.3f} | "
            f"{s['exact_solve_time_max_s']:.3f} | {100 * s['share_proven_optimal']:.0f} % | "
            f"{100 * s['aco_gap_mean']:.2f} / {100 * s['aco_gap_max']:.2f} % | {s['aco_decision_time_median_s']:.3f} | "
            f"{100 * s['heuristic_gap_mean']:.2f} / {100 * s['heuristic_gap_max']:.2f} % | {100 * s['cheap_bound_gap_mean']:.3f} % |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, nargs="+", default=[30, 40, 50])
    parser.add_argument("--max-height", type=int, nargs="+", default=[6, 7, 8])
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("--split", default="test")
    parser.add_argument("--time-limit", type=float, default=10.0, help="exact solver limit per scene [s]")
    parser.add_argument("--seed", type=int, default=0, help="method seed (aco, CP-SAT)")
    parser.add_argument("-o", "--output", default="out/exact_solve_times.json")
    args = parser.parse_args(argv)
    if args.scenes < 1 or args.time_limit <= 0:
        parser.error("--scenes must be >= 1 and --time-limit > 0")

    settings_out = []
    total = len(args.objects) * len(args.max_height) * args.scenes
    with tqdm(total=total, file=sys.stderr, desc="exact solve times") as bar:
        for n in args.objects:
            for h in args.max_height:
                rows = []
                for scene in dataset(args.split, n, h, args.scenes):
                    rows.append(solve_scene(scene, args.time_limit, args.seed))
                    bar.update(1)
                settings_out.append({"n": n, "H": h, **summarise(rows), "rows": rows})
                write_json_atomic(args.output, {"command": " ".join(sys.argv), "time_limit_s": args.time_limit, "split": args.split, "settings": settings_out})
    print(markdown(settings_out, args.time_limit))
    print(f"wrote {args.output}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
