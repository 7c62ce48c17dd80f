"""Calibrate the generator's ``chain_fraction`` against the paper's stack counts (Tables I-III).

Usage: python scripts/calibrate_generator.py --scenes 40 --fractions 0 0.25 0.5 0.75 1 \
    -o out/calibration.json

The paper does not describe how its scenes are drawn beyond n and H, but its tables say how
stackable they are: its best method ("Ours") needs N_g = 8.4 ... 11.4 stacks. For every candidate
fraction this solves the first ``--scenes`` scenes of the *validation* split of each (n, H) with
the exact solver and reports the optimum's mean N_g beside the paper's. The fraction with the
smallest mean squared N_g difference is the calibrated one. The test split (the benchmark) is
never looked at. The target is a stack count, not a plan time or a reduction, so the benchmark's
reduction vs Standard stays a result, not an input.
"""

from __future__ import annotations

import argparse
import sys
from multiprocessing import get_context
from typing import Any

import numpy as np
from tqdm import tqdm

from tamp.atomic_write import write_json_atomic

PAPER_OURS_NG: dict[tuple[int, int], float] = {
    (30, 6): 8.4, (30, 7): 7.7, (30, 8): 7.0,
    (40, 6): 12.2, (40, 7): 10.7, (40, 8): 9.5,
    (50, 6): 13.8, (50, 7): 12.8, (50, 8): 11.4,
}
"""N_g of the paper's method in Tables I-III (30 x 8 prints two "Ours" rows; the second is used)."""

STANDARD_S = {30: 443.0, 40: 593.0, 50: 743.0}


def solve_one(job: tuple[float, int, int, int, float]) -> tuple[float, int, int, int, float, bool]:
    """Exact optimum of one validation scene: (fraction, n, H, N_g, T, proven optimal)."""
    fraction, n, height, index, time_limit = job
    from tamp.generator import dataset
    from tamp.grouping import GroupingProblem, solve_problem
    from tamp.relations import get_relations

    scene = next(dataset("val", n, height, 1, start=index, chain_fraction=fraction))
    plan = solve_problem(GroupingProblem(scene, get_relations(scene, "rules")), "exact",
                         options={"time_limit_s": time_limit})
    return fraction, n, height, plan.n_groups, plan.plan_time_s, bool(plan.info.get("optimal"))


def summarise(results: list[tuple[float, int, int, int, float, bool]]) -> list[dict[str, Any]]:
    """Per fraction: per-setting mean N_g / T / reduction and the squared N_g error vs the paper."""
    rows = []
    for fraction in sorted({r[0] for r in results}):
        settings = {}
        for (n, h), paper in PAPER_OURS_NG.items():
            sel = [r for r in results if r[0] == fraction and r[1] == n and r[2] == h]
            if not sel:
                continue
            ng = float(np.mean([r[3] for r in sel]))
            t = float(np.mean([r[4] for r in sel]))
            settings[f"{n}x{h}"] = {"n_groups": ng, "paper_n_groups": paper, "plan_time_s": t,
                                    "reduction_pct": 100 * (1 - t / STANDARD_S[n]),
                                    "proven_optimal": sum(r[5] for r in sel), "scenes": len(sel)}
        err = float(np.mean([(v["n_groups"] - v["paper_n_groups"]) ** 2 for v in settings.values()]))
        rows.append({"chain_fraction": fraction, "mse_n_groups": err, "settings": settings})
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    keys = list(rows[0]["settings"])
    lines = ["| chain_fraction | " + " | ".join(keys) + " | MSE N_g |", "|---" * (len(keys) + 2) + "|"]
    lines.append("| paper (Ours) | " + " | ".join(f"{rows[0]['settings'][k]['paper_n_groups']:.1f}" for k in keys) + " | |")
    for r in rows:
        cells = " | ".join(f"{r['settings'][k]['n_groups']:.1f}" for k in keys)
        lines.append(f"| {r['chain_fraction']:g} | {cells} | {r['mse_n_groups']:.2f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=40, help="validation scenes per setting and fraction")
    ap.add_argument("--fractions", type=float, nargs="+", default=[0.0, 0.25, 0.5, 0.75, 1.0])
    ap.add_argument("--time-limit", type=float, default=10.0, help="exact solver seconds per scene")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("-o", "--output", default="out/calibration.json")
    args = ap.parse_args(argv)
    if args.scenes < 1 or any(not 0.0 <= f <= 1.0 for f in args.fractions):
        print("error: --scenes must be >= 1 and every --fractions value in [0, 1]", file=sys.stderr)
        return 2
    jobs = [(f, n, h, i, args.time_limit) for f in args.fractions for (n, h) in PAPER_OURS_NG
            for i in range(args.scenes)]
    if args.workers <= 1:
        results = [solve_one(job) for job in tqdm(jobs, desc="scenes", file=sys.stderr)]
    else:
        with get_context("spawn").Pool(args.workers) as pool:
            results = list(tqdm(pool.imap(solve_one, jobs, chunksize=4), total=len(jobs), desc="scenes", file=sys.stderr))
    rows = summarise(results)
    best = min(rows, key=lambda r: r["mse_n_groups"])
    print(markdown(rows))
    print(f"\nbest chain_fraction: {best['chain_fraction']:g} (MSE {best['mse_n_groups']:.2f})")
    write_json_atomic(args.output, {"scenes": args.scenes, "best": best["chain_fraction"], "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
