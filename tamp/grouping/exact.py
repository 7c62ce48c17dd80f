"""Exact: optimal stacking with OR-Tools CP-SAT on the arc model, with a time limit and a gap.

Variables x_ij (j directly on i) exist only for useful arcs (``bounds.arc_model``: S allows them,
the pair fits under W_max, the arc shortens T). Each object has at most one successor and one
predecessor; S is acyclic, so the chosen arcs are chains and need no subtour constraints. When
some chain of S could exceed W_max, load variables carry the cumulative weight up each stack:
x_ij => load_j >= load_i + w_j, with w_j <= load_j <= W_max.

Integer scaling. Weights become integers in units of 1e-6 kg, rounded *conservatively* (weights
up, W_max down, after a 1e-9 float-noise allowance): every stack the solver accepts is valid, and
weights given to 6 decimals (the generator writes 4) are represented exactly; otherwise a stack
within ~1e-5 kg of W_max may be missed. Arc costs become integers in units of 1 / ``cost_scale``
seconds (default 1e-6 s). ``bound_s`` subtracts the worst rounding error (at most 0.5 / cost_scale
per arc, times the most arcs a plan can have), so it is a valid lower bound on the real-valued T,
and it is never below the assignment/Lagrangian bound of ``bounds``. ``optimal`` is claimed when
the real gap (objective_s - bound_s) / objective_s is within ``OPTIMALITY_TOL`` (1e-6), whether
CP-SAT's proof or the cheap bound closes it.

Warm start and early stop. With ``hint`` (default) CP-SAT starts from the ``relax`` plan
(``hint_from=heuristic``: the greedy plan, as before), and with ``stop_at_bound`` (default) a
solution callback stops the search as soon as an incumbent is within ``OPTIMALITY_TOL`` of the
cheap bound (the relaxation's assignment bound with the Lagrangian cap), instead of waiting for
CP-SAT's own proof. ``target_s`` > 0 records ``time_to_target_s``: the solver wall time of the
first incumbent at most that plan time (e.g. relax's), for time-to-equal-quality benchmarks.

Options: time_limit_s (10.0), workers (1), seed (drawn from rng), hint (True), hint_from
(``relax`` or ``heuristic``), stop_at_bound (True), target_s (0: off), cost_scale (1e6).
``time_limit_s`` is CP-SAT's deterministic time (its work units, about seconds on an idle core),
with a wall-clock backstop of ``WALL_BACKSTOP`` times that: with one worker a seed gives the same
plan on a loaded machine too, limit reached or not.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from ortools.sat.python import cp_model

from tamp.errors import TampInputError
from tamp.grouping.bounds import arc_model, group_count_bound, plan_time_bound
from tamp.grouping.heuristic import greedy_groups
from tamp.grouping.method_options import merge_options
from tamp.grouping.plan import MethodResult
from tamp.grouping.problem import GroupingProblem
from tamp.grouping.relax import solve as relax_solve

OPTIMALITY_TOL = 1e-6
WEIGHT_SCALE = 1_000_000
FLOAT_NOISE = 1e-9
WALL_BACKSTOP = 10.0  # the wall-clock limit, in deterministic time limits
DEFAULTS: dict[str, Any] = {"time_limit_s": 10.0, "workers": 1, "seed": None, "hint": True, "stop_at_bound": True,
                            "target_s": 0.0, "cost_scale": 1e6}
HINT_SOURCES = ("relax", "heuristic")


def read_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """Defaults overridden by ``options``; unknown keys or wrong types are input errors."""
    opts = merge_options("exact", DEFAULTS, {k: v for k, v in options.items() if k != "hint_from"})
    opts["hint_from"] = options.get("hint_from", "relax")
    if opts["hint_from"] not in HINT_SOURCES:
        raise TampInputError(f"method 'exact': option hint_from={opts['hint_from']!r}; use relax or heuristic")
    for key in ("time_limit_s", "workers", "cost_scale"):
        if not opts[key] > 0:
            raise TampInputError(f"method 'exact': {key} must be > 0, got {opts[key]!r}")
    return opts


def integer_weights(problem: GroupingProblem) -> tuple[np.ndarray, int]:
    """Weights rounded up and W_max rounded down to integer micro-kilograms (see module doc)."""
    w = np.ceil(problem.weights * WEIGHT_SCALE - FLOAT_NOISE * WEIGHT_SCALE).astype(np.int64)
    cap = math.floor(problem.params.W_max * WEIGHT_SCALE + FLOAT_NOISE * WEIGHT_SCALE)
    return np.maximum(w, 0), int(cap)


def heaviest_chain(useful: np.ndarray, weights: np.ndarray, order: list[int]) -> int:
    """Largest total weight of a chain of useful arcs (``order``: topological, bottoms first)."""
    best = weights.astype(np.int64).copy()
    for i in reversed(order):
        above = np.flatnonzero(useful[i])
        if above.size:
            best[i] = weights[i] + best[above].max()
    return int(best.max()) if best.size else 0


def chains_from_arcs(m: int, arcs: list[tuple[int, int]]) -> list[list[int]]:
    """Groups (bottom to top) from a set of arcs with in- and out-degree <= 1."""
    succ = dict(arcs)
    has_pred = {j for _, j in arcs}
    groups = []
    for start in range(m):
        if start in has_pred:
            continue
        group = [start]
        while group[-1] in succ:
            group.append(succ[group[-1]])
        groups.append(group)
    return groups


class _Incumbents(cp_model.CpSolverSolutionCallback):
    """Counts incumbents, notes when one first reaches ``target``, stops once one is within tolerance of ``bound``."""

    def __init__(self, const: float, scale: float, bound: float, target: float) -> None:
        super().__init__()
        self.const, self.scale, self.bound, self.target = const, scale, bound, target
        self.count = 0
        self.stopped = False
        self.time_to_target: float | None = None

    def on_solution_callback(self) -> None:
        self.count += 1
        t = self.const + self.ObjectiveValue() / self.scale
        if self.target > 0 and self.time_to_target is None and t <= self.target * (1 + OPTIMALITY_TOL):
            self.time_to_target = self.WallTime()
        if t - self.bound <= OPTIMALITY_TOL * t:
            self.stopped = True
            self.StopSearch()


def solve(problem: GroupingProblem, rng: np.random.Generator, options: Mapping[str, Any]) -> MethodResult:
    opts = read_options(options)
    time_limit = opts["time_limit_s"]
    seed = int(rng.integers(0, 2**31 - 1)) if opts["seed"] is None else opts["seed"]
    scale = opts["cost_scale"]

    m = problem.m
    model = arc_model(problem)
    k_lower = group_count_bound(problem, model)
    cheap_bound = plan_time_bound(problem, model, k_lower=k_lower)
    arcs = [(int(i), int(j)) for i, j in zip(*np.nonzero(model.useful), strict=True)]
    max_arcs = m - k_lower

    cp = cp_model.CpModel()
    x = {a: cp.NewBoolVar(f"x_{a[0]}_{a[1]}") for a in arcs}
    out_arcs: list[list[cp_model.IntVar]] = [[] for _ in range(m)]
    in_arcs: list[list[cp_model.IntVar]] = [[] for _ in range(m)]
    for (i, j), var in x.items():
        out_arcs[i].append(var)
        in_arcs[j].append(var)
    for lits in (*out_arcs, *in_arcs):
        if len(lits) > 1:
            cp.AddAtMostOne(lits)
    if arcs:
        cp.Add(sum(x.values()) <= max_arcs)

    w_int, cap = integer_weights(problem)
    order = [i for layer in problem.dag.layers for i in layer]
    needs_loads = heaviest_chain(model.useful, w_int, order) > cap
    load: list[cp_model.IntVar] = []
    if needs_loads:
        load = [cp.NewIntVar(int(w_int[i]), cap, f"load_{i}") for i in range(m)]
        for (i, j), var in x.items():
            cp.Add(load[j] >= load[i] + int(w_int[j])).OnlyEnforceIf(var)

    c_int = {a: int(round(model.cost[a] * scale)) for a in arcs}
    round_err = max((abs(model.cost[a] - c_int[a] / scale) for a in arcs), default=0.0)
    cp.Minimize(sum(c_int[a] * x[a] for a in arcs))

    hint_groups = None
    if opts["hint"]:
        hint_groups = greedy_groups(problem) if opts["hint_from"] == "heuristic" else relax_solve(problem, rng, {}).groups
    if hint_groups is not None:
        kept = {(a, b) for g in hint_groups for a, b in zip(g, g[1:], strict=False) if (a, b) in x}
        for a, var in x.items():
            cp.AddHint(var, int(a in kept))
        if needs_loads:
            for g in chains_from_arcs(m, sorted(kept)):
                total = 0
                for obj in g:
                    total += int(w_int[obj])
                    cp.AddHint(load[obj], total)

    solver = cp_model.CpSolver()
    solver.parameters.max_deterministic_time = time_limit
    solver.parameters.max_time_in_seconds = WALL_BACKSTOP * time_limit
    solver.parameters.num_workers = int(opts["workers"])
    solver.parameters.random_seed = seed
    watch = _Incumbents(model.const, scale, cheap_bound if opts["stop_at_bound"] else -math.inf, opts["target_s"])
    status = solver.Solve(cp, watch)
    status_name = solver.StatusName(status)

    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        chosen = [a for a, var in x.items() if solver.BooleanValue(var)]
        groups = chains_from_arcs(m, chosen)
        scaled_bound = solver.BestObjectiveBound() if arcs else 0.0
        cp_bound = model.const + scaled_bound / scale - round_err * max(max_arcs, 0)
    elif status == cp_model.UNKNOWN:
        groups = hint_groups if hint_groups is not None else [[i] for i in range(m)]
        cp_bound = -math.inf
    else:
        raise RuntimeError(f"CP-SAT returned {status_name} on a problem where single-object stacks are always valid")

    objective = problem.plan_time(groups)
    bound = float(max(cp_bound, cheap_bound))
    if bound > objective * (1 + FLOAT_NOISE):
        raise RuntimeError(f"lower bound {bound} exceeds the plan time {objective}: bound or model bug")
    bound = min(bound, objective)  # float round-off between the arc form and plan_time only
    gap = (objective - bound) / objective if objective > 0 else 0.0
    return MethodResult(
        groups=groups,
        info={
            "optimal": bool(gap <= OPTIMALITY_TOL),
            "status": status_name,
            "objective_s": objective,
            "bound_s": bound,
            "gap": float(gap),
            "solve_time_s": solver.WallTime(),
            "n_arcs": len(arcs),
            "load_constraints": needs_loads,
            "hint_from": opts["hint_from"] if opts["hint"] else None,
            "stopped_at_bound": watch.stopped,
            "time_to_target_s": watch.time_to_target,
            "solutions": watch.count,
            "seed": seed,
        },
    )
