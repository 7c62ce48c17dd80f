"""Time to equal quality: CP-SAT cold vs warm-started from ``relax``, against relax itself.

Usage: python scripts/exact_vs_relax.py --objects 100 200 --max-height 8 --scenes 4 \
    --time-limit 30 -o out/exact_vs_relax.json

For each scene of the test split it runs ``relax`` (default options, its plan time T_r, its
certified gap), then ``exact`` twice with one worker and ``--time-limit`` s:
cold (no hint; ``target_s`` = T_r records when CP-SAT's incumbent first reaches relax's quality)
and warm (hinted with relax's plan, stopping as soon as the cheap bound proves the incumbent
optimal). Every gap is to the best bound known on that scene (max of the relaxation, Lagrangian
and CP-SAT bounds). Writes JSON atomically and prints a markdown table.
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
from tamp.relations import get_relations


def solve_scene(scene: Any, time_limit: float, seed: int) -> dict[str, Any]:
    """relax, cold exact and warm exact on one scene."""
    problem = GroupingProblem(scene, get_relations(scene))
    relax = solve_problem(problem, "relax", seed=seed, options={"bound": "lagrangian"})
    cold = solve_problem(problem, "exact", seed=seed,
                         options={"time_limit_s": time_limit, "hint": False, "target_s": relax.plan_time_s})
    warm = solve_problem(problem, "exact", seed=seed, options={"time_limit_s": time_limit})
    bound = max(relax.info["bound_s"], cold.info["bound_s"], warm.info["bound_s"])
    return {
        "scene": scene.name,
        "bound_s": bound,
        "relax_s": relax.plan_time_s,
        "relax_decision_s": relax.decision_time_s,
        "cold_s": cold.plan_time_s,
        "cold_time_to_relax_s": cold.info["time_to_target_s"],
        "cold_solve_s": cold.info["solve_time_s"],
        "cold_optimal": cold.info["optimal"],
        "warm_s": warm.plan_time_s,
        "warm_solve_s": warm.info["solve_time_s"],
        "warm_optimal": warm.info["optimal"],
        "warm_stopped_at_bound": warm.info["stopped_at_bound"],
    }


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean gaps to the best bound, the cold solver's time to relax's quality, the warm solver's gains."""
    def gap(key: str) -> float:
        return float(np.mean([r[key] / r["bound_s"] - 1 for r in rows]))

    reached = [r["cold_time_to_relax_s"] for r in rows if r["cold_time_to_relax_s"] is not None]
    return {
        "scenes": len(rows),
        "relax_gap": gap("relax_s"),
        "relax_decision_s": float(np.mean([r["relax_decision_s"] for r in rows])),
        "cold_gap": gap("cold_s"),
        "cold_reached_relax": len(reached),
        "cold_time_to_relax_median_s": float(np.median(reached)) if reached else None,
        "warm_gap": gap("warm_s"),
        "warm_better_than_relax": sum(r["warm_s"] < r["relax_s"] - 1e-6 for r in rows),
        "warm_optimal": sum(r["warm_optimal"] for r in rows),
        "warm_solve_median_s": float(np.median([r["warm_solve_s"] for r in rows])),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, nargs="+", default=[100, 200])
    parser.add_argument("--max-height", type=int, nargs="+", default=[8])
    parser.add_argument("--scenes", type=int, default=4)
    parser.add_argument("--time-limit", type=float, default=30.0)
    parser.add_argument("-o", "--out", help="JSON file for per-scene rows and the summary")
    args = parser.parse_args(argv)
    if args.scenes < 1 or args.time_limit <= 0 or min(args.objects) < 1 or not all(1 <= h <= 8 for h in args.max_height):
        print("error: need --scenes >= 1, --time-limit > 0, --objects >= 1 and heights in 1..8", file=sys.stderr)
        return 2
    settings = [(n, h) for n in args.objects for h in args.max_height]
    results: dict[str, Any] = {"time_limit_s": args.time_limit, "settings": {}}
    bar = tqdm(total=len(settings) * args.scenes, desc="exact vs relax", file=sys.stderr)
    for n, h in settings:
        rows = []
        for index, scene in enumerate(dataset("test", n, h, args.scenes)):
            rows.append(solve_scene(scene, args.time_limit, index))
            bar.update(1)
        results["settings"][f"{n}_{h}"] = {"rows": rows, "summary": summarise(rows)}
    bar.close()
    if args.out:
        write_json_atomic(args.out, results)
    print("| n | H | scenes | relax gap | relax time | cold CP-SAT gap | cold reached relax | cold time to relax (median) "
          "| warm CP-SAT gap | warm better than relax | warm proven optimal | warm solve (median) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for key, value in results["settings"].items():
        n, h = key.split("_")
        s = value["summary"]
        to_relax = "-" if s["cold_time_to_relax_median_s"] is None else f"{s['cold_time_to_relax_median_s']:.2f} s"
        print(f"| {n} | {h} | {s['scenes']} | {100 * s['relax_gap']:.2f} % | {1000 * s['relax_decision_s']:.0f} ms "
              f"| {100 * s['cold_gap']:.2f} % | {s['cold_reached_relax']}/{s['scenes']} | {to_relax} "
              f"| {100 * s['warm_gap']:.2f} % | {s['warm_better_than_relax']}/{s['scenes']} | {s['warm_optimal']}/{s['scenes']} "
              f"| {s['warm_solve_median_s']:.1f} s |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
