"""What learning adds over ``relax``: every learned decode measured against relax, scene by scene.

Usage: python scripts/learned_vs_relax.py --settings 30x6 50x8 --scenes 30 -o out/learned_vs_relax.json

On the first ``--scenes`` scenes of the test split per setting, every entry of ``DECODES`` (the
paper's policies greedy and best-of-16 sampled at temperature 1 and 2, the hint-fed ablations
likewise) runs with one torch thread, and so does ``relax`` (default options). Per entry it
reports the mean T / T_relax - 1, on how many scenes it plans strictly faster than relax (by more
than 1e-6 s) and strictly slower, and the mean decision time. Writes JSON atomically and prints a
markdown table.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np
from tqdm import tqdm

from tamp.atomic_write import write_json_atomic
from tamp.grouping import solve_problem
from tamp.policy.scene_pool import parse_settings, problems_for

TOL = 1e-6
DECODES: dict[str, tuple[str, dict[str, Any]]] = {
    "relax": ("relax", {}),
    "hrl greedy": ("hrl", {}),
    "capam greedy": ("capam", {}),
    "amrl greedy": ("amrl", {}),
    "hrl best-of-16, T=1": ("hrl", {"mode": "sample", "samples": 16}),
    "hrl best-of-16, T=2": ("hrl", {"mode": "sample", "samples": 16, "temperature": 2.0}),
    "capam best-of-16, T=1": ("capam", {"mode": "sample", "samples": 16}),
    "hrl_hint greedy": ("hrl_hint", {}),
    "hrl_hint best-of-16, T=4": ("hrl_hint", {"mode": "sample", "samples": 16, "temperature": 4.0}),
    "capam_hint best-of-16, T=2": ("capam_hint", {"mode": "sample", "samples": 16, "temperature": 2.0}),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settings", nargs="+", default=["30x6", "50x8"], help="n x H, e.g. 50x8")
    parser.add_argument("--scenes", type=int, default=30)
    parser.add_argument("-o", "--out", help="JSON file for per-scene times and the summary")
    args = parser.parse_args(argv)
    try:
        settings = parse_settings(args.settings)
    except ValueError as exc:
        print(f"error: --settings: {exc}", file=sys.stderr)
        return 2
    if args.scenes < 1:
        print("error: need --scenes >= 1", file=sys.stderr)
        return 2
    import torch

    torch.set_num_threads(1)
    results: dict[str, Any] = {}
    bar = tqdm(total=len(settings) * args.scenes, desc="learned vs relax", file=sys.stderr)
    for n, h in settings:
        times = {name: [] for name in DECODES}
        decide = {name: [] for name in DECODES}
        for index, problem in enumerate(problems_for("test", n, h, args.scenes)):
            for name, (method, options) in DECODES.items():
                plan = solve_problem(problem, method, seed=index, options=options)
                times[name].append(plan.plan_time_s)
                decide[name].append(plan.decision_time_s)
            bar.update(1)
        relax = np.array(times["relax"])
        summary = {}
        for name in DECODES:
            t = np.array(times[name])
            summary[name] = {
                "vs_relax": float(np.mean(t / relax - 1)),
                "better": int((t < relax - TOL).sum()),
                "worse": int((t > relax + TOL).sum()),
                "decision_s": float(np.mean(decide[name])),
            }
        results[f"{n}x{h}"] = {"times": times, "summary": summary}
    bar.close()
    if args.out:
        write_json_atomic(args.out, results)
    print("| n x H | decode | T / T_relax - 1 | scenes faster than relax | scenes slower | decision (ms, mean) |")
    print("|---|---|---|---|---|---|")
    for key, value in results.items():
        for name, s in value["summary"].items():
            print(f"| {key} | {name} | {100 * s['vs_relax']:+.2f} % | {s['better']}/{args.scenes} | {s['worse']}/{args.scenes} "
                  f"| {1000 * s['decision_s']:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
