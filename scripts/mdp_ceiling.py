"""How close to the optimum a policy trained in the paper's MDP can get: the best plan a beam
search finds inside the low-level masks (tamp.policy.reachable), against exact and the shipped
policies' greedy plans.

Usage: python scripts/mdp_ceiling.py --settings 30x6 40x7 50x8 --scenes 10 --width 64 -o ceiling.json

On the first ``--scenes`` test scenes per setting: exact (the optimum where proven), the greedy
decodes of hrl / capam / amrl, and the beam's best plan in four MDPs: the paper's hrl (Eq. 18
semantic partner first, Eq. 19 lowest layer, no early close, every object in one high-level
layer: the most a learned high level allows), the amrl / capam one (Algorithm-1 start layers),
without the Eq. 19 layer rule, and without either rule. A beam plan is reachable, so its gap is
an upper bound on that MDP's best gap. Writes JSON atomically and prints a markdown table.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from tqdm import tqdm

from tamp.atomic_write import write_json_atomic
from tamp.grouping import solve_problem
from tamp.policy.reachable import best_reachable
from tamp.policy.scene_pool import parse_settings, problems_for

MDPS = {
    "hrl MDP (Eq. 18 + 19, one high-level layer)": dict(semantic_rule=True, layer_rule=True, start_layers="all"),
    "amrl / capam MDP (Eq. 18 + 19, Algorithm-1 layers)": dict(semantic_rule=True, layer_rule=True, start_layers="algorithm1"),
    "without the Eq. 19 layer rule": dict(semantic_rule=True, layer_rule=False, start_layers="all"),
    "without either rule": dict(semantic_rule=False, layer_rule=False, start_layers="all"),
}
POLICIES = ("hrl", "capam", "amrl")


def beam_parser(description: str, scenes: int, width: int, out_help: str) -> argparse.ArgumentParser:
    """The options of the scripts that run a beam search on test scenes: --settings, --scenes,
    --width, -o (scripts/mdp_ceiling.py, scripts/imitation_probe.py)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--settings", nargs="+", default=["30x6", "40x7", "50x8"], help="n x H, e.g. 50x8")
    parser.add_argument("--scenes", type=int, default=scenes)
    parser.add_argument("--width", type=int, default=width, help="beam width")
    parser.add_argument("-o", "--out", help=out_help)
    return parser


def checked_settings(args: argparse.Namespace) -> list[tuple[int, int]] | None:
    """``--settings`` as (n, H) pairs, or None after one ``error:`` line (a bad setting, or
    --scenes / --width below 1)."""
    try:
        settings = parse_settings(args.settings)
    except ValueError as exc:
        print(f"error: --settings: {exc}", file=sys.stderr)
        return None
    if args.scenes < 1 or args.width < 1:
        print("error: need --scenes >= 1, --width >= 1", file=sys.stderr)
        return None
    return settings


def main(argv: list[str] | None = None) -> int:
    parser = beam_parser(__doc__.splitlines()[0], 10, 64, "JSON file for per-scene times and the summary")
    args = parser.parse_args(argv)
    settings = checked_settings(args)
    if settings is None:
        return 2
    import torch

    torch.set_num_threads(1)
    rows = [*POLICIES, *MDPS]
    out: dict = {"width": args.width, "settings": {}}
    bar = tqdm(total=len(settings) * args.scenes, desc="MDP ceiling", file=sys.stderr)
    print("| n x H | plan | mean gap to the optimum | scenes within 3 % | mean beam time (s) |")
    print("|---|---|---|---|---|")
    for n, h in settings:
        times: dict[str, list[float]] = {r: [] for r in ["exact", *rows]}
        proven, beam_s = [], {r: [] for r in MDPS}
        for index, problem in enumerate(problems_for("test", n, h, args.scenes)):
            exact = solve_problem(problem, "exact", seed=index)
            times["exact"].append(exact.plan_time_s)
            proven.append(bool(exact.info.get("optimal", False)))
            for kind in POLICIES:
                times[kind].append(solve_problem(problem, kind, seed=index).plan_time_s)
            for name, rules in MDPS.items():
                t0 = time.process_time()
                times[name].append(best_reachable(problem, args.width, **rules).plan_time_s)
                beam_s[name].append(time.process_time() - t0)
            bar.update(1)
        opt = np.array(times["exact"])
        ok = np.array(proven)
        summary = {}
        for r in rows:
            gap = np.array(times[r])[ok] / opt[ok] - 1
            mean = float(gap.mean()) if gap.size else None  # no scene proven optimal: no gap
            summary[r] = {"gap": mean, "within_3pc": int((gap <= 0.03).sum()), "scenes": int(ok.sum())}
            beam = f"{np.mean(beam_s[r]):.2f}" if r in MDPS else "-"
            shown = "-" if mean is None else f"{mean:+.2%}"
            print(f"| {n}x{h} | {r} | {shown} | {int((gap <= 0.03).sum())}/{int(ok.sum())} | {beam} |", flush=True)
        out["settings"][f"{n}x{h}"] = {"times": times, "proven": proven, "summary": summary}
    bar.close()
    if args.out:
        write_json_atomic(args.out, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
