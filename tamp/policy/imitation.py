"""Imitation warm start (optional stage 0): the low level learns the episodes a beam search finds in its own MDP.

32 minutes of REINFORCE left the paper's three policies on a plateau about 2 % below the greedy
heuristic, while the beam search over the very same masks (tamp.policy.reachable) finds plans
5-8 % below it (width 16, 15-50 objects). A demonstration is such a search's episode: the object
chosen at every step under the policy's own start layers and Eq. 17-19 masks, so every
demonstrated action is one the policy can take. The loss is the cross-entropy of the policy's
masked logits with the demonstrated action, teacher-forced along the episode. It uses only the
time model (the search's objective) and the policy's own inputs; REINFORCE continues from the
imitated weights. Measured (docs/policy.md, "Imitating the MDP's own beam search"): it did not
bring the policies closer to the optimum, and the shipped checkpoints do not use it.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from dataclasses import dataclass

import torch

from tamp.grouping.problem import GroupingProblem
from tamp.policy.batch import make_batch
from tamp.policy.model import GroupingPolicy
from tamp.policy.reachable import beam_search
from tamp.policy.stacking_env import StackingEnv


@dataclass(frozen=True)
class Demonstration:
    """One scene's demonstrated episode: the start layers it was searched under and its actions."""

    problem: GroupingProblem
    start_layer: tuple[int, ...]  # per object (length m)
    actions: tuple[int, ...]  # one object index per step (length m)
    plan_time_s: float


def _rounds(policy: GroupingPolicy, hint_rounds: int | None) -> int:
    return policy.cfg.hint_rounds if hint_rounds is None else hint_rounds


def start_layers_of(policy: GroupingPolicy, problems: list[GroupingProblem],
                    hint_rounds: int | None = None) -> list[tuple[int, ...]]:
    """Each problem's start layers as the policy decodes them: its high level's greedy Eq. 12
    layers (hrl), or Algorithm 1's (amrl, capam). ``hint_rounds`` (here and below): the
    relaxation hint's repair rounds, by default the policy's own."""
    hint_rounds = _rounds(policy, hint_rounds)
    out: list[tuple[int, ...]] = []
    with torch.no_grad():
        for k in range(0, len(problems), 32):
            chunk = problems[k : k + 32]
            layers, _ = policy.choose_layers(make_batch(chunk, hint_rounds=hint_rounds), "greedy")
            out.extend(tuple(int(v) for v in layers[i, : p.m]) for i, p in enumerate(chunk))
    return out


def demonstrate(problem: GroupingProblem, start_layer: tuple[int, ...], width: int, *, semantic_rule: bool,
                layer_rule: bool) -> Demonstration:
    """The beam search's best episode of ``problem`` under these start layers and masks."""
    start = torch.tensor([start_layer], dtype=torch.long)
    found = beam_search(problem, start, width, semantic_rule=semantic_rule, layer_rule=layer_rule)
    return Demonstration(problem, start_layer, found.actions, found.plan_time_s)


def demonstrations(policy: GroupingPolicy, problems: list[GroupingProblem], width: int, *,
                   hint_rounds: int | None = None, progress: bool = False) -> list[Demonstration]:
    """Demonstrations of every problem in the policy's own MDP (its start layers and masks)."""
    from tqdm import tqdm

    cfg = policy.cfg
    layers = start_layers_of(policy, problems, hint_rounds)
    return [
        demonstrate(p, lay, width, semantic_rule=cfg.semantic_rule, layer_rule=cfg.layer_rule)
        for p, lay in tqdm(list(zip(problems, layers, strict=True)), desc="demonstrations", file=sys.stderr, disable=not progress)
    ]


def _forced_steps(policy: GroupingPolicy, demos: list[Demonstration],
                  hint_rounds: int | None) -> Iterator[tuple[StackingEnv, torch.Tensor, torch.Tensor, torch.Tensor]]:
    """Replay ``demos`` together (one padded batch), teacher-forced: yield at every step the env
    before it, the low level's masked logits, the demonstrated actions (0, a no-op, for finished
    and padded scenes) and which scenes are still active."""
    cfg = policy.cfg
    batch = make_batch([d.problem for d in demos], hint_rounds=_rounds(policy, hint_rounds))
    b, n = batch.valid.shape
    start = torch.zeros(b, n, dtype=torch.long)
    steps = max(len(d.actions) for d in demos)
    teacher = torch.zeros(b, steps, dtype=torch.long)
    for i, d in enumerate(demos):
        start[i, : len(d.start_layer)] = torch.tensor(d.start_layer)
        teacher[i, : len(d.actions)] = torch.tensor(d.actions)
    env = StackingEnv(batch, start, semantic_rule=cfg.semantic_rule, layer_rule=cfg.layer_rule)
    cache = policy.stacking.encode(batch, start)
    for t in range(steps):
        yield env, policy.stacking.logits(cache, env), teacher[:, t], env.free.any(dim=1)
        env.step(teacher[:, t])


def imitation_loss(policy: GroupingPolicy, demos: list[Demonstration], hint_rounds: int | None = None) -> torch.Tensor:
    """Mean cross-entropy of the low level's masked logits with the demonstrated actions, per step
    of the episodes (a forced step, with one allowed action, adds 0 and counts), teacher-forced:
    the episode follows the demonstration, not the policy."""
    if policy.cfg.close_action:
        raise ValueError("demonstrations have no early close; imitate with close_action off")
    total = torch.zeros(())
    counted = 0
    for _, logits, actions, active in _forced_steps(policy, demos, hint_rounds):
        chosen = torch.log_softmax(logits, dim=-1).gather(1, actions[:, None]).squeeze(1)
        total = total - torch.where(active, chosen, torch.zeros_like(chosen)).sum()  # finished scenes do not count
        counted += int(active.sum())
    return total / max(counted, 1)


def agreement(policy: GroupingPolicy, demos: list[Demonstration],
              hint_rounds: int | None = None) -> dict[str, tuple[int, int]]:
    """How often the policy's greedy choice is the demonstrated one, teacher-forced, at the
    decisions with more than one allowed action: ``{"open": (agreed, decisions), "continue": ...}``
    (opening a stack, and choosing what goes on the open one). Each scene is replayed alone, so a
    count does not depend on which scenes share its batch."""
    counts = {"open": [0, 0], "continue": [0, 0]}
    with torch.no_grad():
        for d in demos:
            for env, logits, actions, _ in _forced_steps(policy, [d], hint_rounds):
                if int(env.action_mask[0].sum()) > 1:
                    c = counts["open" if bool(env.opening[0]) else "continue"]
                    c[0] += int(logits[0].argmax()) == int(actions[0])
                    c[1] += 1
    return {k: (v[0], v[1]) for k, v in counts.items()}
