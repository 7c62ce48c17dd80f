"""Checkpoints against exact and against the beam search of their own MDP: gap to the optimum,
and how often their greedy choice is the search's (tamp.policy.imitation.agreement).

Usage: python scripts/imitation_probe.py --checkpoints hrl=tamp/policies/hrl_default.pt capam=runs/capam.pt \
    --settings 30x6 40x7 50x8 --scenes 20 --width 16 -o probe.json

On the first ``--scenes`` test scenes per setting, one torch thread; gaps over the scenes exact
proves optimal (their count is in the JSON). ``kind=path`` names the
policy kind (hrl, capam, amrl) and its checkpoint. The agreement counts, teacher-forced along each
demonstration, the decisions with more than one allowed action: opening a stack, and choosing
what goes on the open one. Writes JSON atomically and prints a markdown table.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from mdp_ceiling import beam_parser, checked_settings

from tamp.atomic_write import write_json_atomic
from tamp.errors import TampInputError
from tamp.policy.config import POLICY_KINDS
from tamp.policy.scene_pool import problems_for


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
    parser = beam_parser(__doc__.splitlines()[0], 20, 16, "JSON file for the results")
    parser.add_argument("--checkpoints", nargs="+", required=True, help="kind=path, e.g. hrl=tamp/policies/hrl_default.pt")
    args = parser.parse_args(argv)
    settings = checked_settings(args)
    if settings is None:
        return 2
    import torch

    from tamp.grouping import solve_problem
    from tamp.policy.checkpoint import load_policy
    from tamp.policy.imitation import agreement, demonstrations

    torch.set_num_threads(1)
    try:
        policies = [(label, kind, path, load_policy(path, kind)) for label, kind, path in parse_checkpoints(args.checkpoints)]
    except (ValueError, TampInputError) as exc:
        print(f"error: --checkpoints: {exc}", file=sys.stderr)
        return 2
    out: dict = {"width": args.width, "settings": {}}
    print("| n x H | checkpoint | gap to the optimum | agrees when opening | agrees when continuing |")
    print("|---|---|---|---|---|")
    for n, h in settings:
        problems = problems_for("test", n, h, args.scenes)
        exact = [solve_problem(p, "exact") for p in problems]
        proven = np.array([bool(e.info.get("optimal", False)) for e in exact])
        optimum = np.array([e.plan_time_s for e in exact])
        rows = {}
        for label, kind, path, policy in policies:
            times = np.array([solve_problem(p, kind, options={"checkpoint": str(path)}).plan_time_s for p in problems])
            agreed = agreement(policy, demonstrations(policy, problems, args.width))
            gap = float(100 * np.mean(times[proven] / optimum[proven] - 1)) if proven.any() else None
            rows[label] = {"gap_pct": gap, "proven_scenes": int(proven.sum()), "agreement": agreed}
            share = {k: a / max(d, 1) for k, (a, d) in agreed.items()}
            shown = "-" if gap is None else f"{gap:.2f} %"
            print(f"| {n} x {h} | {label} | {shown} | {share['open']:.3f} | {share['continue']:.3f} |", flush=True)
        out["settings"][f"{n}x{h}"] = rows
    if args.out:
        write_json_atomic(args.out, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
