"""Batched low-level environment (paper Sec. II-D): allocate objects one by one into stacks.

State per scene: free flags t, the top of the open stack (or none), its load, the plan so far.
The action is an object index; ``action_mask`` encodes Eq. 17-19 so every episode yields a
valid plan by construction:

- Eq. 17, a new stack: a free object in the lowest free layer of ``start_layer`` (the high
  level's layering, or Algorithm 1's), weight <= W_max;
- Eq. 18, on top of object a: free, S[a, j] = 1, load + w_j <= W_max, and (``semantic_rule``)
  a semantic partner of a when one is feasible;
- Eq. 19 (``layer_rule``), otherwise: the same, restricted to the lowest Algorithm-1 layer among
  the feasible objects (the nearest layer above a);
- when nothing fits, the stack closes and the next action starts a new one (Eq. 17);
- with ``close_action``, action N (one past the last object) closes an open stack early: the
  paper only closes a stack when nothing fits, which forces a stack whose planned next object
  no longer fits (W_max) to take some other stack's object instead (docs/policy.md).

The action space is N + 1 wide. An episode takes m allocations plus its early closes (at most
2m steps); padded and finished scenes take a no-op action 0. Plan time
is accumulated in float64 with the same formula as ``tamp.time_model.plan_time``.
"""

from __future__ import annotations

import torch

from tamp.policy.batch import WEIGHT_EPS, ProblemBatch

BIG_LAYER = 1 << 20


class StackingEnv:
    """Vectorised stacking episodes over a ProblemBatch."""

    def __init__(
        self,
        batch: ProblemBatch,
        start_layer: torch.Tensor | None = None,
        *,
        semantic_rule: bool = False,
        layer_rule: bool = False,
        close_action: bool = False,
    ) -> None:
        self.batch = batch
        self.start_layer = batch.layer if start_layer is None else start_layer
        self.semantic_rule = semantic_rule
        self.layer_rule = layer_rule
        self.close_action = close_action
        b, n = batch.valid.shape
        dev = batch.valid.device
        self.free = batch.valid.clone()
        self.top = torch.full((b,), -1, dtype=torch.long, device=dev)
        self.load = torch.zeros(b, dtype=torch.float64, device=dev)
        self.n_groups = torch.zeros(b, dtype=torch.long, device=dev)
        self.path = torch.zeros(b, dtype=torch.float64, device=dev)
        self.actions: list[torch.Tensor] = []
        self.starts: list[torch.Tensor] = []
        self.active_log: list[torch.Tensor] = []
        self._rows = torch.arange(b, device=dev)
        self._heights: torch.Tensor | None = None
        self.action_mask = self._mask()

    @property
    def heights(self) -> torch.Tensor:
        """(B, N) longest chain of free objects starting at each free object (cached per state)."""
        if self._heights is None:
            self._heights = chain_heights(self.batch, self.free)
        return self._heights

    @property
    def done(self) -> torch.Tensor:
        return ~self.free.any(dim=1)

    @property
    def all_done(self) -> bool:
        return not bool(self.free.any())

    def _continuations(self) -> torch.Tensor:
        """(B, N) objects that may go on the open stack (Eq. 18/19); all False with no open stack."""
        b = self.batch
        top = self.top.clamp(min=0)
        has_top = (self.top >= 0)[:, None]
        fits = (b.weight + self.load[:, None]) <= (b.w_max[:, None] + WEIGHT_EPS)
        cand = self.free & b.support[self._rows, top] & fits & has_top
        if self.semantic_rule:
            sem = cand & b.semantic[self._rows, top]
            cand = torch.where(sem.any(dim=1, keepdim=True), sem, cand)
            restrict = ~sem.any(dim=1, keepdim=True)
        else:
            restrict = torch.ones_like(has_top)
        if self.layer_rule:
            lay = torch.where(cand, b.layer, BIG_LAYER)
            lowest = cand & (b.layer == lay.min(dim=1, keepdim=True).values)
            cand = torch.where(restrict, lowest, cand)
        return cand

    def _starts(self) -> torch.Tensor:
        """(B, N) objects that may open a new stack (Eq. 17)."""
        b = self.batch
        lay = torch.where(self.free, self.start_layer, BIG_LAYER)
        lowest = self.free & (self.start_layer == lay.min(dim=1, keepdim=True).values)
        return lowest & (b.weight <= b.w_max[:, None] + WEIGHT_EPS)

    def _mask(self) -> torch.Tensor:
        cont = self._continuations()
        closed = ~cont.any(dim=1)
        self.top = torch.where(closed, torch.full_like(self.top, -1), self.top)
        nodes = torch.where(closed[:, None], self._starts(), cont)
        close = (~closed & self.free.any(dim=1)) if self.close_action else torch.zeros_like(closed)
        mask = torch.cat([nodes, close[:, None]], dim=1)
        idle = ~mask.any(dim=1)
        mask[:, 0] |= idle  # finished or padded scenes: a no-op action 0
        return mask

    def select(self, rows: torch.Tensor) -> StackingEnv:
        """A new environment holding the episodes of ``rows`` (repeats allowed), state and history
        copied, for searches that branch one state into several."""
        env = object.__new__(StackingEnv)
        env.batch = self.batch.index(rows)
        env.start_layer = self.start_layer[rows]
        env.semantic_rule, env.layer_rule, env.close_action = self.semantic_rule, self.layer_rule, self.close_action
        env.free, env.top, env.load = self.free[rows], self.top[rows], self.load[rows]
        env.n_groups, env.path = self.n_groups[rows], self.path[rows]
        env.actions = [a[rows] for a in self.actions]
        env.starts = [a[rows] for a in self.starts]
        env.active_log = [a[rows] for a in self.active_log]
        env._rows = torch.arange(len(rows), device=rows.device)
        env._heights = None
        env.action_mask = self.action_mask[rows]
        return env

    @property
    def close_index(self) -> int:
        """The action that closes the open stack early (N)."""
        return self.batch.n_max

    @property
    def opening(self) -> torch.Tensor:
        """(B,) True where the next action opens a new stack."""
        return self.top < 0

    def step(self, action: torch.Tensor) -> None:
        """Allocate object ``action[b]`` in scene b, or close its stack (action N), per the mask."""
        active = self.free.any(dim=1)
        allowed = self.action_mask[self._rows, action]
        if not bool((allowed | ~active).all()):
            raise ValueError("action outside the action mask")
        closing = active & (action == self.close_index)
        if bool(closing.any()):
            self.top = torch.where(closing, torch.full_like(self.top, -1), self.top)
            active = active & ~closing
            action = torch.where(closing, torch.zeros_like(action), action)
        b = self.batch
        opening = (self.top < 0) & active
        top = self.top.clamp(min=0)
        hop = b.dist[self._rows, top, action]
        self.path = self.path + torch.where(active & ~opening, hop, torch.zeros_like(hop))
        self.n_groups = self.n_groups + opening.long()
        w = b.weight[self._rows, action]
        self.load = torch.where(opening, w, torch.where(active, self.load + w, self.load))
        self.free = self.free.clone()
        self.free[self._rows, action] &= ~active
        self.top = torch.where(active, action, self.top)
        self.actions.append(action)
        self.starts.append(opening)
        self.active_log.append(active)
        self._heights = None
        self.action_mask = self._mask()

    def plan_time(self) -> torch.Tensor:
        """(B,) float64 T of the (finished) plans: the table form or Eq. 20 per scene."""
        b = self.batch
        k = self.n_groups.double()
        n = b.n_objects.double()
        handling = b.C1 * (n - b.per_object_form * k)
        transport = (2 * k - 1).clamp(min=0) * b.L1 / b.v2
        return handling + self.path / b.v1 + transport

    def groups(self) -> list[list[list[int]]]:
        """The plans as index groups, bottom to top, one list per scene."""
        if not self.actions:
            return [[] for _ in range(self.batch.size)]
        acts = torch.stack(self.actions, 1).tolist()
        starts = torch.stack(self.starts, 1).tolist()
        active = torch.stack(self.active_log, 1).tolist()
        plans = []
        for a_row, s_row, v_row in zip(acts, starts, active, strict=True):
            groups: list[list[int]] = []
            for a, s, v in zip(a_row, s_row, v_row, strict=True):
                if not v:
                    continue
                if s:
                    groups.append([a])
                else:
                    groups[-1].append(a)
            plans.append(groups)
        return plans


def chain_heights(batch: ProblemBatch, free: torch.Tensor) -> torch.Tensor:
    """(B, N) objects in the longest chain of free objects starting at each free object."""
    f = free.float()
    s = batch.support_f * f[:, None, :]
    h = f
    steps = int(batch.n_layers.max()) if batch.size else 0
    for _ in range(max(steps - 1, 0)):
        h = f + f * (s * h[:, None, :]).amax(dim=2)
    return h
