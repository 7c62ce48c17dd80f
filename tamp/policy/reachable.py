"""The best plan the low-level MDP can reach: a beam search over StackingEnv's own action masks.

A learned decoder can only produce plans its masks allow. With the paper's rules (Eq. 17 start,
Eq. 18 semantic partner first, Eq. 19 lowest layer, no early close: tamp.policy.stacking_env)
that set excludes many optimal plans, so the best of it bounds from below what any policy
trained in that MDP can reach. The search keeps the ``width`` states of lowest
``partial T + lower bound of the rest`` (the assignment relaxation over the free objects and the
open stack's top: tamp.grouping.bounds' arc form), merging states with the same free objects,
top and load. Its plan is reachable by construction; with ``width`` large enough it is the
MDP's optimum (the tests compare it with enumerating every episode of small problems).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch

from tamp.grouping.bounds import ArcModel, arc_model, relaxed_arc_cost
from tamp.grouping.problem import GroupingProblem
from tamp.policy.batch import make_batch
from tamp.policy.stacking_env import StackingEnv

StartLayers = Literal["all", "algorithm1"]


@dataclass(frozen=True)
class Reachable:
    """The best plan found in the MDP: index groups (bottom to top), their plan time T and the
    episode's actions (one object index per step: the demonstration tamp.policy.imitation learns)."""

    groups: list[list[int]]
    plan_time_s: float
    actions: tuple[int, ...] = ()


def partial_time(env: StackingEnv, problem: GroupingProblem, model: ArcModel) -> np.ndarray:
    """(B,) the arc form's T of each episode's plan so far (tamp.grouping.bounds): the constant
    plus the cost of every stacking arc made; a finished episode's equals its plan time."""
    arcs = (problem.m - env.free[:, :problem.m].numpy().sum(axis=1)) - env.n_groups.numpy()
    return model.const + env.path.numpy() / problem.params.v1 + model.per_arc * arcs


def remaining_bound(model: ArcModel, free: np.ndarray, top: int) -> float:
    """Least arc cost the free objects (and the open stack's ``top``, -1 for none) can still add:
    a min-cost matching of their useful arcs (each object at most one successor and one
    predecessor; W_max ignored)."""
    cols = np.flatnonzero(free)
    return relaxed_arc_cost(model, 0.0, np.append(cols, top) if top >= 0 else cols, cols)


def best_reachable(problem: GroupingProblem, width: int = 64, *, semantic_rule: bool = True, layer_rule: bool = True,
                   start_layers: StartLayers = "all") -> Reachable:
    """Beam search of ``width`` over the low-level MDP with the given masks (no early close).

    ``start_layers``: "all" puts every object in one high-level layer (Eq. 17 then lets any free
    object open a stack: the most a learned high level can allow), "algorithm1" opens from
    Algorithm 1's lowest free layer (the amrl / capam setting).
    """
    if start_layers not in ("all", "algorithm1"):
        raise ValueError(f"start_layers must be 'all' or 'algorithm1', got {start_layers!r}")
    batch = make_batch([problem])
    start = torch.ones_like(batch.layer) if start_layers == "all" else batch.layer
    return beam_search(problem, start, width, semantic_rule=semantic_rule, layer_rule=layer_rule)


def beam_search(problem: GroupingProblem, start_layer: torch.Tensor, width: int = 64, *, semantic_rule: bool = True,
                layer_rule: bool = True) -> Reachable:
    """Beam search of ``width`` over the low-level MDP that opens stacks by ``start_layer`` ((1, N)
    high-level layers, Eq. 17) under the given masks; see best_reachable."""
    if width < 1:
        raise ValueError(f"width must be >= 1, got {width}")
    if tuple(start_layer.shape) != (1, problem.m):
        raise ValueError(f"start_layer must have shape (1, {problem.m}), got {tuple(start_layer.shape)}")
    model, m = arc_model(problem), problem.m
    env = StackingEnv(make_batch([problem]), start_layer, semantic_rule=semantic_rule, layer_rule=layer_rule)
    while not env.all_done:
        rows, actions = torch.nonzero(env.action_mask[:, :m], as_tuple=True)
        cand = env.select(rows)
        cand.step(actions)
        free = cand.free[:, :m].numpy()
        partial = partial_time(cand, problem, model)
        tops, loads = cand.top.numpy(), cand.load.numpy()
        score = partial + np.array([remaining_bound(model, free[r], int(tops[r])) for r in range(len(tops))])
        kept: dict[tuple, int] = {}
        for r in np.argsort(score, kind="stable"):
            # a closed stack's load no longer matters: only an open one's limits what may follow
            load = round(float(loads[r]), 9) if tops[r] >= 0 else 0.0
            kept.setdefault((free[r].tobytes(), int(tops[r]), load), int(r))
            if len(kept) == width:
                break
        env = cand.select(torch.tensor(sorted(kept.values(), key=lambda r: score[r])))
    times = env.plan_time()
    best = int(torch.argmin(times))
    actions = tuple(int(a[best]) for a in env.actions)
    return Reachable(env.groups()[best], float(times[best]), actions)
