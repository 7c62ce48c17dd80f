"""Relax: the assignment relaxation (tamp.grouping.relaxation) decoded into a valid plan, with a certificate.

1. Solve the relaxation (a min-cost path cover of S over arcs whose two objects fit under W_max
   together, ignoring W_max otherwise); its time is a lower bound on the optimum.
2. Decode: follow each chain bottom to top; a chain heavier than W_max is cut into W_max-feasible
   stacks at the cuts that lose the least (an exact dynamic programme per chain).
3. Repair (W_max): while some chain was cut, forbid the arcs the decode cut (``forbid=cuts``;
   ``forbid=first``: the arc where each chain first exceeds W_max, the policies' hint rule) and
   solve the assignment again, up to ``repair_rounds`` times; keep the best decoded plan. With
   ``dives`` > 1 the other rule's child of each repair is kept aside and the next dive starts
   from the cheapest one (a limited-discrepancy search over repairs).
4. Optionally (``search`` > 0 passes) improve the plan by tail exchanges between stacks
   (tamp.grouping.local_search), a test-time search with no learning.

``info`` reports ``bound_s`` (the relaxation's bound, or with ``bound=lagrangian`` the stronger
Lagrangian bound of tamp.grouping.bounds, which costs ~40 more assignments), ``gap`` (the plan's
certified distance from the optimum: (T - bound) / T), ``optimal`` (gap within 1e-6), and how
the plan was found: the repairs before its decode, the chains that were still overweight, the
cuts the decode made, the assignments charged to the budget and really solved, and the search's moves.

Options: repair_rounds (200), forbid (``cuts``), dives (4), max_assignments (40: the search's
budget: ~55 ms of one core at 200 objects; children kept aside are charged when kept and solved only if a later dive needs them), search (0: off; else the most
improvement passes), bound (``assignment`` or ``lagrangian``). Deterministic (no randomness).
"""

from __future__ import annotations

import heapq
from collections.abc import Mapping
from typing import Any

import numpy as np

from tamp.errors import TampInputError
from tamp.grouping.bounds import WEIGHT_TOL, ArcModel, arc_model, plan_time_bound
from tamp.grouping.local_search import improve_by_tail_exchange
from tamp.grouping.method_options import merge_options
from tamp.grouping.plan import MethodResult
from tamp.grouping.problem import GroupingProblem
from tamp.grouping.relaxation import assign, first_overweight_arcs, initial_relaxation

DEFAULTS: dict[str, Any] = {"repair_rounds": 200, "dives": 4, "max_assignments": 40, "search": 0, "bound": "assignment",
                            "forbid": "cuts"}
OPTIMALITY_TOL = 1e-6


def read_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """Defaults overridden by ``options``; unknown keys, wrong types or values are input errors."""
    words = {"bound": ("assignment", "lagrangian"), "forbid": ("first", "cuts")}
    opts = merge_options("relax", {k: v for k, v in DEFAULTS.items() if k not in words}, {k: v for k, v in options.items() if k not in words})
    for key, allowed in words.items():
        opts[key] = options.get(key, DEFAULTS[key])
        if opts[key] not in allowed:
            raise TampInputError(f"method 'relax': option {key}={opts[key]!r}; use {' or '.join(allowed)}")
    for key in ("dives", "max_assignments"):
        if opts[key] < 1:
            raise TampInputError(f"method 'relax': option {key} must be >= 1, got {opts[key]}")
    for key in ("repair_rounds", "search"):
        if opts[key] < 0:
            raise TampInputError(f"method 'relax': option {key} must be >= 0, got {opts[key]}")
    return opts


def successor_chains(succ: np.ndarray) -> list[list[int]]:
    """The chains (bottom to top) of a successor array with in- and out-degree <= 1."""
    has_pred = np.zeros(len(succ), dtype=bool)
    has_pred[succ[succ >= 0]] = True
    chains = []
    for start in np.flatnonzero(~has_pred):
        chain = [int(start)]
        while succ[chain[-1]] >= 0:
            chain.append(int(succ[chain[-1]]))
        chains.append(chain)
    return chains


def cut_chain(chain: list[int], weights: np.ndarray, w_max: float, model: ArcModel) -> list[list[int]]:
    """``chain`` split into consecutive stacks under ``w_max`` with the least total arc cost kept.

    best[k]: least arc cost of the first k objects split into feasible stacks; a stack
    chain[j:k] costs the sum of its arcs. O(len^2); chains are at most a few dozen objects long.
    """
    k_len = len(chain)
    arc = np.array([model.cost[a, b] for a, b in zip(chain, chain[1:], strict=False)])
    prefix_w = np.concatenate([[0.0], np.cumsum(weights[chain])])
    prefix_c = np.concatenate([[0.0], np.cumsum(arc)])
    best = np.full(k_len + 1, np.inf)
    best[0] = 0.0
    back = np.zeros(k_len + 1, dtype=np.int64)
    for k in range(1, k_len + 1):
        for j in range(k - 1, -1, -1):
            if prefix_w[k] - prefix_w[j] > w_max + WEIGHT_TOL:
                break
            value = best[j] + prefix_c[k - 1] - prefix_c[j]
            if value < best[k]:
                best[k], back[k] = value, j
    stacks = []
    k = k_len
    while k > 0:
        stacks.append(chain[back[k] : k])
        k = int(back[k])
    return stacks[::-1]


def decode_successors(problem: GroupingProblem, succ: np.ndarray, model: ArcModel) -> tuple[list[list[int]], int, list[tuple[int, int]]]:
    """(groups, overweight chains, cut arcs): the chains of ``succ``, each cut to fit W_max at least loss."""
    groups: list[list[int]] = []
    overweight = 0
    cut_arcs: list[tuple[int, int]] = []
    w_max = problem.params.W_max
    for chain in successor_chains(succ):
        if float(problem.weights[chain].sum()) <= w_max + WEIGHT_TOL:
            groups.append(chain)
            continue
        stacks = cut_chain(chain, problem.weights, w_max, model)
        overweight += 1
        cut_arcs.extend((lower[-1], upper[0]) for lower, upper in zip(stacks, stacks[1:], strict=False))
        groups.extend(stacks)
    return groups, overweight, cut_arcs


def arc_cost_of(succ: np.ndarray, model: ArcModel, cut_arcs: list[tuple[int, int]]) -> float:
    """Sum of the arc costs of ``succ``'s arcs minus those cut: T - const of the decoded plan."""
    rows = np.flatnonzero(succ >= 0)
    total = float(model.cost[rows, succ[rows]].sum())
    return total - float(sum(model.cost[a, b] for a, b in cut_arcs))


def repaired_plan(
    problem: GroupingProblem, model: ArcModel, rounds: int, forbid: str, dives: int = 1, max_assignments: int = 10**9
) -> tuple[list[list[int]], dict[str, int], float]:
    """(groups, stats, bound): the best decoded plan over the repair rounds and how it was found.

    A dive repairs with ``forbid`` until no chain is overweight (or ``rounds`` repairs); at each
    repair the other forbid rule's child is kept aside, and with ``dives`` > 1 the next dive starts
    from the kept child whose assignment is cheapest (a limited-discrepancy search). The search
    stops once ``max_assignments`` assignments have been charged (the first dive always ends).

    A child kept aside is charged to the budget when it is kept but solved only when a next dive
    needs the cheapest one: when the first dive uses up the budget (long repair chains, the slow
    cases at 100-200 objects) its children are never solved. The plan is the same as solving
    each child at once; ``assignments`` counts the charged ones, ``solved`` those really solved.
    """
    gain, forbidden, succ, bound = initial_relaxation(problem, fit_pairs=True)
    other = "first" if forbid == "cuts" else "cuts"
    best: tuple[float, list[list[int]], int, int, int] | None = None
    aside: list[tuple[float, int, np.ndarray, np.ndarray, int]] = []
    pending: list[tuple[int, np.ndarray, int]] = []  # children charged but not yet solved: (order, forbidden, depth)
    start: tuple[np.ndarray, np.ndarray, int] | None = (forbidden, succ, 0)
    pushed, charged, solved = 0, 1, 1
    for dive in range(dives):
        if start is None:
            break
        forbidden, succ, depth = start
        while True:
            groups, overweight, cut_arcs = decode_successors(problem, succ, model)
            t = arc_cost_of(succ, model, cut_arcs)
            if best is None or t < best[0] - 1e-12:
                best = (t, groups, overweight, len(cut_arcs), depth)
            if not overweight or depth >= rounds:
                break
            if dive + 1 < dives and charged < max_assignments:
                alt = forbidden.copy()
                for a, b in first_overweight_arcs(problem, succ) if other == "first" else cut_arcs:
                    alt[a, b] = True
                pushed += 1
                charged += 1
                pending.append((pushed, alt, depth + 1))
            for a, b in cut_arcs if forbid == "cuts" else first_overweight_arcs(problem, succ):
                forbidden[a, b] = True
            succ = assign(problem, gain, forbidden)
            charged += 1
            solved += 1
            depth += 1
        start = None
        if (aside or pending) and charged < max_assignments:
            for order, alt, alt_depth in pending:
                alt_succ = assign(problem, gain, alt)
                solved += 1
                value = float(gain[np.flatnonzero(alt_succ >= 0), alt_succ[alt_succ >= 0]].sum())
                heapq.heappush(aside, (-value, order, alt, alt_succ, alt_depth))
            pending = []
            _, _, forbidden, succ, depth = heapq.heappop(aside)
            start = (forbidden, succ, depth)
    assert best is not None
    stats = {"overweight_chains": best[2], "cuts": best[3], "repairs": best[4], "assignments": charged, "solved": solved}
    return best[1], stats, bound


def solve(problem: GroupingProblem, rng: np.random.Generator, options: Mapping[str, Any]) -> MethodResult:
    """The relaxation's best repaired plan (optionally improved by search) with its bound and certified gap."""
    opts = read_options(options)
    model = arc_model(problem)
    groups, stats, bound = repaired_plan(problem, model, opts["repair_rounds"], opts["forbid"], opts["dives"], opts["max_assignments"])
    moves = 0
    if opts["search"]:
        groups, moves = improve_by_tail_exchange(problem, groups, model, max_passes=opts["search"])
    if opts["bound"] == "lagrangian":
        bound = max(bound, plan_time_bound(problem, model))
    objective = problem.plan_time(groups)
    bound = min(bound, objective)  # float round-off between the arc form and plan_time only
    gap = (objective - bound) / objective if objective > 0 else 0.0
    return MethodResult(
        groups=groups,
        info={
            "bound_s": float(bound),
            "bound": opts["bound"],
            "objective_s": float(objective),
            "gap": float(gap),
            "optimal": bool(gap <= OPTIMALITY_TOL),
            **stats,
            "search_moves": moves,
        },
    )
