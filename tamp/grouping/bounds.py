"""Cheap lower bounds on the number of groups K and the plan time T, plus the arc form of T.

Arc form (exact rewrite of the one time model, used by the bounds, ``exact`` and ``aco``):
with K = m - A for a plan with A stacking arcs (j directly on i),

    T = const + sum over arcs (i, j) of cost[i, j]
    const = C1 * m + (2m - 1) * L1 / v2                (form "table"; "eq20" drops C1 * m)
    cost[i, j] = d_ij / v1 - 2 * L1 / v2 (+ C1 for "eq20")

An arc with cost >= 0 never helps (cutting a stack there keeps both parts feasible), so only
*useful* arcs are kept: S allows them, the two objects fit under W_max together, cost < 0.

Bounds on K: m minus a maximum matching of the useful arcs (minimum chain cover ignoring W_max),
ceil(m / longest useful chain), ceil(total weight / W_max).
Bound on T: min-cost assignment over useful arcs (exact without the weight cap, because S is
acyclic, so every matching is a set of chains), strengthened by a Lagrangian multiplier on
"at most m - K_lb arcs"; any multiplier >= 0 gives a valid bound, we search for a good one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

from tamp.dag import longest_chain
from tamp.grouping.problem import GroupingProblem

WEIGHT_TOL = 1e-9  # same slack as check_groups / feasible_next


@dataclass(frozen=True)
class ArcModel:
    """T = const + sum of cost[i, j] over the plan's arcs; ``useful[i, j]``: arc worth considering."""

    const: float
    cost: np.ndarray
    useful: np.ndarray
    per_arc: float = 0.0  # the part of every arc's cost that does not depend on its distance

    def time_of(self, groups: list[list[int]] | tuple[tuple[int, ...], ...]) -> float:
        """T through the arc form (tests check it equals ``problem.plan_time``)."""
        return self.const + float(sum(self.cost[a, b] for g in groups for a, b in zip(g, g[1:], strict=False)))


def arc_model(problem: GroupingProblem) -> ArcModel:
    """The arc form of ``problem.plan_time`` for this problem's parameters and time form."""
    p = problem.params
    m = problem.m
    eq20 = problem.time_form == "eq20"
    const = (0.0 if eq20 else p.C1 * m) + (2 * m - 1) * p.L1 / p.v2
    per_arc = -2.0 * p.L1 / p.v2 + (p.C1 if eq20 else 0.0)
    cost = problem.distances / p.v1 + per_arc
    pair_fits = problem.weights[:, None] + problem.weights[None, :] <= p.W_max + WEIGHT_TOL
    useful = problem.support & pair_fits & (cost < 0)
    np.fill_diagonal(useful, False)
    return ArcModel(const=float(const), cost=cost, useful=useful, per_arc=float(per_arc))


@dataclass(frozen=True)
class LowerBounds:
    """Lower bounds on K and T with the parts they are the max of (for reports)."""

    n_groups: int
    plan_time_s: float
    parts: dict[str, float]


def group_count_bound_parts(problem: GroupingProblem, model: ArcModel | None = None) -> dict[str, int]:
    """The three group-count bounds by name."""
    model = model or arc_model(problem)
    m = problem.m
    if m == 0:
        return {"matching": 0, "chain": 0, "weight": 0}
    matched = maximum_bipartite_matching(csr_matrix(model.useful.astype(np.int8)), perm_type="column")
    matching = m - int((matched >= 0).sum())
    chain = math.ceil(m / longest_chain(model.useful.astype(np.int64)))
    weight = math.ceil(float(problem.weights.sum()) / problem.params.W_max - WEIGHT_TOL)
    return {"matching": matching, "chain": chain, "weight": max(weight, 1)}


def group_count_bound(problem: GroupingProblem, model: ArcModel | None = None) -> int:
    """A lower bound on the number of groups of any valid plan."""
    return max(group_count_bound_parts(problem, model).values())


def relaxed_arc_cost(model: ArcModel, penalty: float = 0.0, rows: np.ndarray | None = None,
                     cols: np.ndarray | None = None) -> float:
    """min over matchings of useful arcs of sum (cost + penalty); 0 for the empty matching.
    ``rows`` / ``cols``: only arcs from those objects to those (default: all of them)."""
    useful, cost = model.useful, model.cost
    if rows is not None or cols is not None:
        pick = np.ix_(np.arange(len(cost)) if rows is None else rows, np.arange(len(cost)) if cols is None else cols)
        useful, cost = useful[pick], cost[pick]
    if cost.size == 0:
        return 0.0
    c = np.where(useful, np.minimum(cost + penalty, 0.0), 0.0)
    r, k = linear_sum_assignment(c)
    return float(c[r, k].sum())


def plan_time_bound(
    problem: GroupingProblem,
    model: ArcModel | None = None,
    k_lower: int | None = None,
    iterations: int = 40,
) -> float:
    """A lower bound on T: the assignment relaxation with a Lagrangian cap on the arc count."""
    model = model or arc_model(problem)
    if problem.m == 0:
        return 0.0
    k_lower = group_count_bound(problem, model) if k_lower is None else k_lower
    max_arcs = problem.m - k_lower

    def dual(penalty: float) -> float:
        return model.const + relaxed_arc_cost(model, penalty) - penalty * max_arcs

    best = dual(0.0)
    if not model.useful.any():
        return best
    lo, hi = 0.0, float(-model.cost[model.useful].min())
    # the dual is concave in the penalty: golden-section search for its maximum
    ratio = (math.sqrt(5) - 1) / 2
    a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    fa, fb = dual(a), dual(b)
    for _ in range(iterations):
        if fa < fb:
            lo, a, fa = a, b, fb
            b = lo + ratio * (hi - lo)
            fb = dual(b)
        else:
            hi, b, fb = b, a, fa
            a = hi - ratio * (hi - lo)
            fa = dual(a)
    return max(best, fa, fb, dual(hi))


def lower_bounds(problem: GroupingProblem) -> LowerBounds:
    """Both bounds, computed once from one arc model."""
    model = arc_model(problem)
    parts = group_count_bound_parts(problem, model)
    k = max(parts.values())
    t = plan_time_bound(problem, model, k_lower=k)
    return LowerBounds(
        n_groups=k,
        plan_time_s=t,
        parts={**{f"groups_{name}": float(v) for name, v in parts.items()}, "assignment_s": model.const + relaxed_arc_cost(model, 0.0)},
    )
