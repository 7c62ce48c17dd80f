"""REINFORCE training of the grouping policies (paper Sec. II-E), two stages for ``hrl``.

Reward R = -T from the batched time model (identical to tamp.time_model.plan_time). Baseline: the
shared multi-sample baseline (POMO-style): every scene is decoded ``samples`` times and each
sample's baseline is the mean time of the *other* samples of the same scene. It costs no extra
rollout (a greedy-rollout baseline doubles the decoding on 2 CPU cores), is unbiased (leave-one-out)
and removes the between-scene variance, which dominates when n runs from 9 to 50. Advantages are
divided by the scene's object count so small and large scenes weigh alike.

Stage 1 trains the high level with the heuristic stacker in the loop; stage 2 samples both levels,
updating the low level every step and the high level every ``high_every`` steps with its own
(smaller) learning rate. ``amrl`` / ``capam`` have only the low level and train in one stage.
An optional stage 0 (``imitation_steps``, before the others) warm-starts the low level on beam
search episodes of its own MDP (tamp.policy.imitation); its search time counts as training time.
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from tamp.atomic_write import write_json_atomic
from tamp.errors import TampInputError
from tamp.generator import DEFAULT_CHAIN_FRACTION
from tamp.grouping.heuristic import greedy_groups
from tamp.grouping.problem import GroupingProblem
from tamp.policy.batch import make_batch
from tamp.policy.checkpoint import read_checkpoint, save_policy
from tamp.policy.config import PolicyConfig
from tamp.policy.imitation import Demonstration, demonstrations, imitation_loss
from tamp.policy.model import GroupingPolicy
from tamp.policy.scene_pool import mixed_pool, problems_for

LOG_FIELDS = ("step", "stage", "wall_s", "train_T", "train_ratio_heuristic", "loss", "eval_T", "eval_ratio_heuristic", "eval_groups")


@dataclass(frozen=True)
class TrainConfig:
    """Everything that determines a training run (stored in every checkpoint)."""

    policy: PolicyConfig = field(default_factory=PolicyConfig)
    stage1_steps: int = 100
    stage2_steps: int = 400
    imitation_steps: int = 0  # stage 0: cross-entropy with beam search episodes (0: the paper's REINFORCE only)
    imitation_width: int = 16  # beam width of the demonstrations
    imitation_batch: int = 64  # scenes per imitation step
    batch_scenes: int = 16
    samples: int = 8
    lr: float = 1e-3
    lr_high: float = 3e-4
    high_every: int = 4
    n_min: int = 9
    n_max: int = 50
    h_min: int = 4
    h_max: int = 8
    pool_size: int = 2000
    chain_fraction: float = DEFAULT_CHAIN_FRACTION  # generator mix of the training and validation scenes
    eval_settings: tuple[tuple[int, int], ...] = ((15, 4), (30, 6), (50, 8))
    eval_scenes: int = 24
    eval_every: int = 50
    checkpoint_every: int = 50
    max_wall_s: float = 0.0  # 0: no limit
    seed: int = 0
    threads: int = 1
    init_from: str = ""  # checkpoint whose weights the run started from ("" = fresh)

    def __post_init__(self) -> None:
        if self.pool_size < self.batch_scenes:
            raise TampInputError(f"--pool-size {self.pool_size} is below --batch-scenes {self.batch_scenes}: "
                                 "a step draws that many different scenes; raise the pool or lower the batch")
        if self.imitation_steps:
            if self.policy.close_action:
                raise TampInputError("--imitation-steps: the demonstrations have no early close; "
                                     "add --no-close-action (or --paper)")
            if self.policy.high_level and (self.stage1_steps or not self.init_from):
                raise TampInputError("--imitation-steps: stage 0 searches its demonstrations under the high level's "
                                     "layers, so the high level must be trained already and not retrained: pass "
                                     "--stage1-steps 0 with --init-from a trained hrl")
            if self.imitation_batch < 1 or self.imitation_width < 1:
                raise TampInputError("--imitation-steps: need an imitation batch and a beam width of at least 1")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["policy"] = self.policy.to_dict()
        d["eval_settings"] = [list(s) for s in self.eval_settings]
        return d

    @staticmethod
    def from_dict(d: dict[str, Any]) -> TrainConfig:
        d = dict(d)
        d["policy"] = PolicyConfig.from_dict(d["policy"])
        d["eval_settings"] = tuple(tuple(s) for s in d["eval_settings"])
        d.setdefault("chain_fraction", 0.0)  # configs written before the field trained on the uniform mix
        return TrainConfig(**d)

    @property
    def total_steps(self) -> int:
        return self.imitation_steps + (self.stage1_steps if self.policy.high_level else 0) + self.stage2_steps


# What a resumed run must repeat: everything that decides its data, stages and updates
RESUME_SAME = ("policy", "seed", "imitation_steps", "imitation_width", "imitation_batch", "stage1_steps", "batch_scenes",
               "samples", "lr", "lr_high", "high_every", "n_min", "n_max", "h_min", "h_max", "pool_size", "chain_fraction",
               "eval_settings", "eval_scenes")


def stage_of(cfg: TrainConfig, step: int) -> int:
    """0 while the low level imitates, 1 while the high level trains against the heuristic
    stacker, else 2."""
    if step < cfg.imitation_steps:
        return 0
    return 1 if cfg.policy.high_level and step < cfg.imitation_steps + cfg.stage1_steps else 2


def leave_one_out_advantage(times: torch.Tensor, samples: int, n_objects: torch.Tensor) -> torch.Tensor:
    """(B*k,) advantage (baseline - T) / n with the mean of the other samples of a scene as baseline."""
    t = times.view(-1, samples)
    baseline = (t.sum(dim=1, keepdim=True) - t) / max(samples - 1, 1)
    return ((baseline - t) / n_objects.view(-1, samples).double()).view(-1).float()


def heuristic_times(problems: list[GroupingProblem]) -> np.ndarray:
    return np.array([p.plan_time(greedy_groups(p)) for p in problems])


class Trainer:
    """Owns the policy, optimisers, data and logs of one run in ``out_dir``."""

    def __init__(
        self, cfg: TrainConfig, out_dir: str | Path, *, resume: bool = False, progress: bool = True, init_from: str | Path | None = None
    ) -> None:
        self.cfg = cfg
        self.out = Path(out_dir)
        self.progress = progress
        torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        self.policy = GroupingPolicy(cfg.policy)
        low = list(self.policy.stacking.parameters())
        self.opt_low = torch.optim.Adam(low, lr=cfg.lr)
        self.opt_high = torch.optim.Adam(self.policy.layering.parameters(), lr=cfg.lr_high) if self.policy.layering else None
        self.rng = np.random.default_rng(cfg.seed)
        self.gen = torch.Generator().manual_seed(cfg.seed)
        self.step = 0
        self.wall = 0.0
        init_from = init_from or cfg.init_from or None
        if init_from is not None and not resume:
            self._init_weights(init_from)
        if resume:
            self._resume()
        self.pool = mixed_pool("train", cfg.pool_size, (cfg.n_min, cfg.n_max), (cfg.h_min, cfg.h_max), cfg.seed,
                               chain_fraction=cfg.chain_fraction)
        self.eval_problems = [p for n, h in cfg.eval_settings
                              for p in problems_for("val", n, h, cfg.eval_scenes, chain_fraction=cfg.chain_fraction)]
        self.eval_heuristic = float(heuristic_times(self.eval_problems).mean())
        self._demos: list[Demonstration] | None = None

    @property
    def checkpoint(self) -> Path:
        return self.out / "checkpoint.pt"

    def _init_weights(self, path: str | Path) -> None:
        """Start from another checkpoint's weights (same architecture; masks and hints may differ)."""
        from tamp.policy.checkpoint import load_policy

        source = load_policy(path, self.cfg.policy.kind)
        try:
            self.policy.load_state_dict(source.state_dict())
        except RuntimeError as exc:
            raise TampInputError(f"{path}: its weights do not fit this policy config ({str(exc).splitlines()[0]})") from None

    def _resume(self) -> None:
        payload = read_checkpoint(self.checkpoint)
        saved = TrainConfig.from_dict(payload["meta"]["train_config"])
        differ = [f for f in RESUME_SAME if getattr(saved, f) != getattr(self.cfg, f)]
        if differ:
            what = ", ".join(f"{f} {getattr(saved, f)!r} (now {getattr(self.cfg, f)!r})" for f in differ[:3])
            raise TampInputError(f"{self.checkpoint}: was trained with other options: {what}; resume with the same "
                                 "options (only the step counts of stage 2, the time limit, the evaluation and "
                                 "checkpoint periods and the threads may change)")
        self.policy.load_state_dict(payload["state_dict"])
        self.opt_low.load_state_dict(payload["opt_low"])
        if self.opt_high is not None:
            self.opt_high.load_state_dict(payload["opt_high"])
        self.step = int(payload["meta"]["step"])
        self.wall = float(payload["meta"]["wall_s"])
        self.rng.bit_generator.state = json.loads(payload["numpy_rng"])
        self.gen.set_state(payload["torch_rng"])

    def save(self) -> None:
        meta = {"step": self.step, "wall_s": self.wall, "train_config": self.cfg.to_dict()}
        extra = {
            "opt_low": self.opt_low.state_dict(),
            "opt_high": self.opt_high.state_dict() if self.opt_high else None,
            "numpy_rng": json.dumps(self.rng.bit_generator.state),
            "torch_rng": self.gen.get_state(),
        }
        save_policy(self.checkpoint, self.policy, meta, extra)

    def evaluate(self) -> tuple[float, float]:
        """(mean greedy T, mean number of groups) on the held-out split."""
        self.policy.eval()
        times, groups = [], []
        with torch.no_grad():
            for k in range(0, len(self.eval_problems), 32):
                r = self.policy.rollout(make_batch(self.eval_problems[k : k + 32], hint_rounds=self.cfg.policy.hint_rounds), "greedy")
                times.extend(r.plan_time.tolist())
                groups.extend(r.n_groups.tolist())
        self.policy.train()
        return float(np.mean(times)), float(np.mean(groups))

    def demos(self) -> list[Demonstration]:
        """The pool's demonstrations, searched when stage 0 first needs them (again after a
        resume inside stage 0: the same search, its time counted again)."""
        if self._demos is None:
            self._demos = demonstrations(self.policy, self.pool, self.cfg.imitation_width,
                                         hint_rounds=self.cfg.policy.hint_rounds, progress=self.progress)
        return self._demos

    def imitation_step(self) -> dict[str, float]:
        """Stage 0: one cross-entropy step on ``imitation_batch`` demonstrations."""
        cfg = self.cfg
        demos = self.demos()
        picks = self.rng.choice(len(demos), size=min(cfg.imitation_batch, len(demos)), replace=False)
        chosen = [demos[i] for i in picks]
        loss = imitation_loss(self.policy, chosen, cfg.policy.hint_rounds)
        self.opt_low.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.policy.parameters(), 1.0)
        self.opt_low.step()
        return {"stage": 0, "loss": float(loss.detach())}  # no rollout, so no train_T

    def train_step(self) -> dict[str, float]:
        cfg = self.cfg
        stage = stage_of(cfg, self.step)
        if stage == 0:
            return self.imitation_step()
        picks = self.rng.choice(len(self.pool), size=cfg.batch_scenes, replace=False)
        problems = [self.pool[i] for i in picks]
        batch = make_batch(problems, hint_rounds=cfg.policy.hint_rounds).repeat(cfg.samples)
        low_mode = "heuristic" if stage == 1 else "sample"
        r = self.policy.rollout(batch, "sample", low_mode=low_mode, gen=self.gen)
        adv = leave_one_out_advantage(r.plan_time, cfg.samples, batch.n_objects)
        update_high = self.opt_high is not None and (stage == 1 or self.step % cfg.high_every == 0)
        logp = r.logp_low if stage == 2 else torch.zeros_like(r.logp_low)
        if update_high:
            logp = logp + r.logp_high
        loss = -(adv * logp).mean()
        self.opt_low.zero_grad()
        if self.opt_high is not None:
            self.opt_high.zero_grad()
        if logp.requires_grad:
            loss.backward()
            torch.nn.utils.clip_grad_norm_(self.policy.parameters(), 1.0)
            if stage == 2:
                self.opt_low.step()
            if update_high:
                self.opt_high.step()
        heur = heuristic_times(problems[: max(1, cfg.batch_scenes // 4)])
        own = r.plan_time.view(cfg.batch_scenes, cfg.samples).mean(dim=1)[: len(heur)].numpy()
        return {"stage": stage, "train_T": float(r.plan_time.mean()), "train_ratio_heuristic": float(own.mean() / heur.mean()), "loss": float(loss.detach())}

    def _log(self, row: dict[str, Any]) -> None:
        path = self.out / "train_log.csv"
        new = not path.exists()
        with path.open("a", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, fieldnames=LOG_FIELDS)
            if new:
                writer.writeheader()
            writer.writerow({k: row.get(k, "") for k in LOG_FIELDS})

    def run(self) -> dict[str, float | int]:
        """Train to ``total_steps`` (or ``max_wall_s``), logging, evaluating and checkpointing."""
        from tqdm import tqdm

        cfg = self.cfg
        self.out.mkdir(parents=True, exist_ok=True)
        write_json_atomic(self.out / "train_config.json", cfg.to_dict())
        if self.step == 0:
            eval_t, eval_g = self.evaluate()
            self._log({"step": 0, "stage": stage_of(cfg, 0), "wall_s": 0.0, "eval_T": eval_t, "eval_ratio_heuristic": eval_t / self.eval_heuristic, "eval_groups": eval_g})
        bar = tqdm(total=cfg.total_steps, initial=self.step, desc=f"train {cfg.policy.kind}", file=sys.stderr, disable=not self.progress)
        last = {}
        while self.step < cfg.total_steps:
            if cfg.max_wall_s and self.wall >= cfg.max_wall_s:
                break
            start = time.perf_counter()
            row = self.train_step()
            self.step += 1
            self.wall += time.perf_counter() - start
            row.update(step=self.step, wall_s=round(self.wall, 2))
            if self.step % cfg.eval_every == 0 or self.step == cfg.total_steps:
                eval_t, eval_g = self.evaluate()
                row.update(eval_T=eval_t, eval_ratio_heuristic=eval_t / self.eval_heuristic, eval_groups=eval_g)
                last = row
            self._log(row)
            if self.step % cfg.checkpoint_every == 0 or self.step == cfg.total_steps:
                self.save()
            bar.update(1)
            if "train_T" in row:
                bar.set_postfix(stage=row["stage"], T=f"{row['train_T']:.1f}", vs_heur=f"{row['train_ratio_heuristic']:.3f}")
            else:
                bar.set_postfix(stage=row["stage"], loss=f"{row['loss']:.3f}")
        bar.close()
        self.save()
        if not last or last.get("step") != self.step:
            eval_t, eval_g = self.evaluate()
            last = {"step": self.step, "eval_T": eval_t, "eval_ratio_heuristic": eval_t / self.eval_heuristic, "eval_groups": eval_g}
        return {k: v if isinstance(v, int) else float(v) for k, v in last.items()  # counts stay integers
                if isinstance(v, (int, float)) and not math.isnan(float(v))}
