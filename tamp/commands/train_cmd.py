"""``tamp train --kind hrl|amrl|capam --out DIR [...]``: REINFORCE training of a grouping policy (optionally after an imitation warm start)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tamp.checks import SEED, float_flag, int_flag, output_dir, output_file
from tamp.commands.generator_options import add_chain_fraction_argument, chain_fraction_of
from tamp.errors import TampInputError
from tamp.policy.config import PolicyConfig


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="train a learned grouping policy (hrl, amrl, capam)")
    p.add_argument("--kind", choices=("hrl", "amrl", "capam"), default="hrl")
    p.add_argument("--out", type=output_dir, required=True, help="run folder: checkpoint.pt, train_log.csv, train_config.json")
    p.add_argument("--stage1-steps", type=int_flag(0, MAX_STEPS), default=100, help="hrl only: high level with the heuristic stacker")
    p.add_argument("--imitation-steps", type=int_flag(0, MAX_STEPS), default=0,
                   help="stage 0 (before the others): the low level imitates beam search episodes of its own MDP (default 0: REINFORCE only)")
    p.add_argument("--imitation-width", type=int_flag(1, 4096), default=16, help="beam width of the demonstrations")
    p.add_argument("--stage2-steps", type=int_flag(0, MAX_STEPS), default=400, help="both levels (the only stage for amrl/capam)")
    p.add_argument("--batch-scenes", type=int_flag(1, 4096), default=16)
    p.add_argument("--samples", type=int_flag(2, 1024), default=8, help="rollouts per scene (shared baseline, >= 2)")
    p.add_argument("--lr", type=LEARNING_RATE, default=1e-3, help="learning rate (0 < lr <= 1)")
    p.add_argument("--lr-high", type=LEARNING_RATE, default=3e-4, help="high-level learning rate (0 < lr <= 1)")
    p.add_argument("--high-every", type=int_flag(1, MAX_STEPS), default=4, help="stage 2: update the high level every k steps")
    p.add_argument("--moments", type=int_flag(1, 8), default=3, help="p: capsules from moments 1..p")
    p.add_argument("--dim", type=_dim, default=64, help=f"embedding size: a multiple of {HEADS} (the attention heads), 8..1024")
    p.add_argument("--attention-layers", type=int_flag(1, 16), default=None, help="default 1 (hrl), 3 (amrl)")
    p.add_argument("--no-close-action", action="store_true", help="only close a stack when nothing fits (as printed)")
    p.add_argument("--semantic-rule", action="store_true", help="Eq. 18 as a hard mask")
    p.add_argument("--layer-rule", action="store_true", help="Eq. 19 as a hard mask")
    p.add_argument("--no-hint", action="store_true", help="drop the assignment-relaxation features")
    p.add_argument("--no-priors", action="store_true", help="no hand-set score priors (chain/hop/hint/start/close gains)")
    p.add_argument("--paper", action="store_true",
                   help="the paper's method: --no-hint --no-priors --no-close-action --semantic-rule --layer-rule")
    p.add_argument("--n-range", default="9,50", help="objects per training scene, inclusive")
    p.add_argument("--h-range", default="4,8", help="maximum stack heights, inclusive")
    p.add_argument("--pool-size", type=int_flag(1, 1_000_000), default=2000, help="training scenes (generator 'train' split)")
    add_chain_fraction_argument(p, "the training and validation scenes' objects")
    p.add_argument("--eval-every", type=int_flag(1, MAX_STEPS), default=50)
    p.add_argument("--eval-scenes", type=int_flag(1, 100_000), default=24, help="per evaluation setting ('val' split)")
    p.add_argument("--eval-settings", help="held-out evaluation settings, objects x maximum height, comma-separated "
                   "(default 15x4,30x6,50x8; pick ones near --n-range / --h-range)")
    p.add_argument("--max-minutes", type=float_flag(0.0, 100_000.0), default=0.0, help="stop after this much training time (0: none)")
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--threads", type=int_flag(1, 1024), default=1)
    p.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.pt")
    p.add_argument("--init-from", help="start from this checkpoint's weights (fine-tuning)")
    p.add_argument("--hint-rounds", type=int_flag(0, 1000), default=0, help="W_max repair rounds of the relaxation hint")
    p.add_argument("--export", type=output_file, help="also write the weights-only policy (+ .json) here, e.g. tamp/policies/hrl_default.pt")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)


MAX_STEPS = 10_000_000
LEARNING_RATE = float_flag(0.0, 1.0, lo_open=True)
HEADS = PolicyConfig.heads


def _dim(text: str) -> int:
    """--dim: a multiple of the attention heads, 8..1024."""
    value = int_flag(8, 1024)(text)
    if value % HEADS:
        raise argparse.ArgumentTypeError(f"{value} must be a multiple of {HEADS} (the attention heads)")
    return value


def _pair(text: str, name: str) -> tuple[int, int]:
    try:
        lo, hi = (int(v) for v in text.split(","))
    except ValueError:
        raise TampInputError(f"{name} {text!r}: expected two integers like 9,50") from None
    if lo > hi or lo < 1:
        raise TampInputError(f"{name} {text!r}: need 1 <= low <= high")
    return lo, hi


def _settings(text: str) -> tuple[tuple[int, int], ...]:
    """--eval-settings: ``NxH[,NxH...]`` within the generator's own bounds (the catalogue's chain
    heights, ``tamp scene generate``'s object count)."""
    from tamp.catalogue import max_catalogue_height
    from tamp.commands.scene_cmd import MAX_OBJECTS

    top = max_catalogue_height()
    out = []
    for item in text.split(","):
        try:
            n, h = (int(v) for v in item.strip().lower().split("x"))
        except ValueError:
            raise TampInputError(f"--eval-settings {text!r}: expected settings like 15x4,30x6 "
                                 "(objects x maximum height)") from None
        if not 1 <= h <= top or not h <= n <= MAX_OBJECTS:
            raise TampInputError(f"--eval-settings {item.strip()!r}: need 1 <= H <= {top} and H <= N <= {MAX_OBJECTS}")
        out.append((n, h))
    return tuple(out)


def _run(args: argparse.Namespace) -> int:
    from tamp.policy.checkpoint import save_policy
    from tamp.policy.training import TrainConfig, Trainer

    n_lo, n_hi = _pair(args.n_range, "--n-range")
    h_lo, h_hi = _pair(args.h_range, "--h-range")
    eval_settings = _settings(args.eval_settings) if args.eval_settings is not None else TrainConfig.eval_settings
    if h_hi > 8 or n_lo < h_lo:
        raise TampInputError("--h-range reaches at most 8 and --n-range must start at or above the smallest height")
    fraction = chain_fraction_of(args)
    attn = args.attention_layers if args.attention_layers is not None else (3 if args.kind == "amrl" else 1)
    policy = PolicyConfig(
        kind=args.kind,
        moments=args.moments,
        dim=args.dim,
        attention_layers=attn,
        close_action=not (args.no_close_action or args.paper),
        semantic_rule=args.semantic_rule or args.paper,
        layer_rule=args.layer_rule or args.paper,
        relaxation_hint=not (args.no_hint or args.paper),
        priors=not (args.no_priors or args.paper),
        hint_rounds=args.hint_rounds,
    )
    cfg = TrainConfig(
        policy=policy,
        stage1_steps=args.stage1_steps,
        stage2_steps=args.stage2_steps,
        imitation_steps=args.imitation_steps,
        imitation_width=args.imitation_width,
        batch_scenes=args.batch_scenes,
        samples=args.samples,
        lr=args.lr,
        lr_high=args.lr_high,
        high_every=args.high_every,
        n_min=n_lo,
        n_max=n_hi,
        h_min=h_lo,
        h_max=h_hi,
        pool_size=args.pool_size,
        chain_fraction=fraction,
        eval_settings=eval_settings,
        eval_scenes=args.eval_scenes,
        eval_every=args.eval_every,
        checkpoint_every=args.eval_every,
        max_wall_s=args.max_minutes * 60.0,
        seed=args.seed,
        threads=args.threads,
        init_from=args.init_from or "",
    )
    if args.resume and not (Path(args.out) / "checkpoint.pt").is_file():
        raise TampInputError(f"--resume: {args.out}/checkpoint.pt does not exist; drop --resume to start a new run")
    trainer = Trainer(cfg, args.out, resume=args.resume, progress=not args.quiet)
    summary = trainer.run()
    summary["heuristic_eval_T"] = trainer.eval_heuristic
    if args.export:
        meta = {"step": trainer.step, "wall_s": trainer.wall, "train_config": cfg.to_dict(), "eval": summary}
        save_policy(args.export, trainer.policy, meta)
    print(json.dumps(summary))
    return 0
