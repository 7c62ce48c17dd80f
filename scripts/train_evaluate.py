"""Evaluate grouping methods side by side on test scenes (quality of trained checkpoints).

    python scripts/train_evaluate.py --settings 30x6 50x8 --count 50 \\
        --methods heuristic hrl capam amrl exact -o runs/eval.json

Per (n, H): mean plan time T_1, mean groups N_g, mean decision time (one call per scene, after a
warm-up call), and the mean gap to the reference method (``--reference``, default exact with
``--exact-time-limit``). ``--option LABEL:KEY=VALUE`` passes method options (JSON values); a method
may be given as ``LABEL=METHOD`` to run one method twice with different options, e.g.
``hrl_dag=hrl --option hrl_dag:layers=algorithm1``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
import torch
from tqdm import tqdm

from tamp.atomic_write import write_json_atomic
from tamp.commands.generator_options import add_chain_fraction_argument, chain_fraction_of
from tamp.errors import TampInputError
from tamp.grouping import solve_problem
from tamp.policy.batch import make_batch
from tamp.policy.learned_method import policy_for
from tamp.policy.scene_pool import parse_settings, problems_for


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--settings", nargs="+", default=["30x6", "40x7", "50x8"], help="NxH")
    ap.add_argument("--count", type=int, default=50)
    ap.add_argument("--split", default="test")
    add_chain_fraction_argument(ap, "the test scenes' objects")
    ap.add_argument("--methods", nargs="+", default=["heuristic", "hrl", "exact"])
    ap.add_argument("--reference", default="exact")
    ap.add_argument("--exact-time-limit", type=float, default=10.0)
    ap.add_argument("--option", action="append", default=[], metavar="METHOD:KEY=VALUE")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--throughput", action="store_true", help="also time one batched greedy decode of all scenes per learned method")
    ap.add_argument("-o", "--output")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    method_of = {spec.partition("=")[0]: (spec.partition("=")[2] or spec) for spec in args.methods}
    labels = list(method_of)
    options: dict[str, dict] = {m: {} for m in labels}
    options.setdefault("exact", {})["time_limit_s"] = args.exact_time_limit
    for item in args.option:
        method, _, kv = item.partition(":")
        key, _, value = kv.partition("=")
        try:
            options.setdefault(method, {})[key] = json.loads(value)
        except json.JSONDecodeError:
            options.setdefault(method, {})[key] = value
    report = {"command": " ".join(sys.argv), "settings": {}}
    try:
        fraction = chain_fraction_of(args)
        settings = parse_settings(args.settings)
    except (TampInputError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for setting, (n, h) in zip(args.settings, settings, strict=True):
        problems = problems_for(args.split, n, h, args.count, chain_fraction=fraction)
        rows: dict[str, dict[str, list[float]]] = {m: {"T": [], "N_g": [], "decision_s": []} for m in labels}
        for method in labels:
            solve_problem(problems[0], method_of[method], options=options.get(method))  # warm-up (loads checkpoints)
            for k, p in enumerate(tqdm(problems, desc=f"{setting} {method}", file=sys.stderr)):
                start = time.perf_counter()
                plan = solve_problem(p, method_of[method], seed=k, options=options.get(method))
                rows[method]["decision_s"].append(time.perf_counter() - start)
                rows[method]["T"].append(plan.plan_time_s)
                rows[method]["N_g"].append(plan.n_groups)
        ref = np.array(rows[args.reference]["T"]) if args.reference in rows else None
        summary = {}
        for method, r in rows.items():
            t = np.array(r["T"])
            summary[method] = {
                "T_mean": float(t.mean()),
                "N_g_mean": float(np.mean(r["N_g"])),
                "decision_ms_mean": float(np.mean(r["decision_s"]) * 1e3),
                "decision_ms_median": float(np.median(r["decision_s"]) * 1e3),
            }
            if ref is not None:
                summary[method]["gap_to_reference_pct"] = float(np.mean(t / ref - 1) * 100)
        if args.throughput:
            for method in [m for m in labels if method_of[m] in ("hrl", "amrl", "capam")]:
                policy, _ = policy_for(method_of[method], options.get(method, {}).get("checkpoint"))
                rounds = options.get(method, {}).get("hint_rounds", policy.cfg.hint_rounds)
                start = time.perf_counter()
                dag = options.get(method, {}).get("layers") == "algorithm1"
                with torch.inference_mode():
                    policy.rollout(make_batch(problems, hint_rounds=rounds), "greedy", algorithm1_layers=dag)
                elapsed = time.perf_counter() - start
                summary[method]["batched_scenes_per_s"] = len(problems) / elapsed
        report["settings"][setting] = summary
        print(f"n={n} H={h} ({args.count} {args.split} scenes)")
        for method, s in summary.items():
            gap = f"  gap {s['gap_to_reference_pct']:6.2f} %" if "gap_to_reference_pct" in s else ""
            rate = f"  batched {s['batched_scenes_per_s']:.0f} scenes/s" if "batched_scenes_per_s" in s else ""
            print(f"  {method:10s} T {s['T_mean']:8.2f}  N_g {s['N_g_mean']:6.2f}  decision {s['decision_ms_median']:8.2f} ms (median){gap}{rate}")
    if args.output:
        write_json_atomic(args.output, report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
