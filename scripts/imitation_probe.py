"""Checkpoints against exact and against the beam search of their own MDP: gap to the optimum,
and how often their greedy choice is the search's (tamp.policy.imitation.agreement).

Usage: python scripts/imitation_probe.py --checkpoints hrl=tamp/policies/hrl_default.pt capam=runs/capam.pt \
    --settings 30x6 40x7 50x8 --scenes 20 --width 16 -o probe.json

On the first ``--scenes`` test scenes per setting, one torch thread. ``kind=path`` names the
policy kind (hrl, capam, amrl) and its checkpoint. The agreement counts, teacher-forced along each
demonstration, the decisions with more than one allowed action: opening a stack, and choosing
what goes on the open one. Writes JSON atomically and prints a markdown table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from tamp.atomic_write import write_json_atomic
from tamp.policy.config import POLICY_KINDS
from tamp.policy.scene_pool import parse_settings, problems_for


def parse_checkpoints(texts: list[str]) -> list[tuple[str, str, Path]]:
    """``kind=path`` entries as (label, kind, path); ValueError naming the first bad one."""
    out = []
    for text in texts:
        kind, sep, path = text.partition("=")
        if not sep or kind not in POLICY_KINDS:
            raise ValueError(f"{text!r} is not kind=path with kind one of {', '.join(POLICY_KINDS)}")
        if not Path(path).is_file():
            raise ValueError(f"{text!r}: {path} is not a file")
        out.append((text, kind, Path(path)))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoints", nargs="+", required=True, help="kind=path, e.g. hrl=tamp/policies/hrl_default.pt")
    parser.add_argument("--settings", nargs="+", default=["30x6", "40x7", "50x8"], help="n x H, e.g. 50x8")
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("--width", type=int, default=16, help="beam width of the demonstrations")
    parser.add_argument("-o", "--out", help="JSON file for the results")
    args = parser.parse_args(argv)
    try:
        settings = parse_settings(args.settings)
        checkpoints = parse_checkpoints(args.checkpoints)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.scenes < 1 or args.width < 1:
        print("error: need --scenes >= 1 and --width >= 1", file=sys.stderr)
        return 2
    import torch

    from tamp.grouping import solve_problem
    from tamp.policy.checkpoint import load_policy
    from tamp.policy.imitation import agreement, demonstrations

    torch.set_num_threads(1)
    policies = [(label, kind, path, load_policy(path, kind)) for label, kind, path in checkpoints]
    out: dict = {"width": args.width, "settings": {}}
    print("| n x H | checkpoint | gap to the optimum | agrees when opening | agrees when continuing |")
    print("|---|---|---|---|---|")
    for n, h in settings:
        problems = problems_for("test", n, h, args.scenes)
        optimum = np.array([solve_problem(p, "exact").plan_time_s for p in problems])
        rows = {}
        for label, kind, path, policy in policies:
            times = np.array([solve_problem(p, kind, options={"checkpoint": str(path)}).plan_time_s for p in problems])
            agreed = agreement(policy, demonstrations(policy, problems, args.width))
            rows[label] = {"gap_pct": float(100 * np.mean(times / optimum - 1)), "agreement": agreed}
            share = {k: a / max(d, 1) for k, (a, d) in agreed.items()}
            print(f"| {n} x {h} | {label} | {rows[label]['gap_pct']:.2f} % | {share['open']:.3f} | {share['continue']:.3f} |", flush=True)
        out["settings"][f"{n}x{h}"] = rows
    if args.out:
        write_json_atomic(args.out, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
