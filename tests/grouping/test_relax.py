"""relax: the relaxation's chains decoded into valid plans, with an honest bound and gap."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from tamp.cli import main
from tamp.errors import TampInputError
from tamp.grouping import GroupingProblem, check_groups, solve_problem
from tamp.grouping.bounds import arc_model
from tamp.grouping.local_search import improve_by_tail_exchange
from tamp.grouping.relax import cut_chain
from tamp.grouping.relaxation import relaxed_successors
from tamp.relations import get_relations
from tamp.scene import save_scene

from .conftest import problem_of
from .dag_scenes import random_dag_scenes


def index_groups(problem, plan):
    index = problem.scene.index_of()
    return [[index[i] for i in g] for g in plan.groups]


@pytest.mark.parametrize("form", ["table", "eq20"])
@pytest.mark.parametrize(("n", "h", "seed"), [(9, 4, 0), (15, 5, 1), (20, 6, 2), (30, 8, 3)])
def test_bound_and_gap_are_honest_against_the_exact_optimum(n, h, seed, form):
    p = problem_of(n, h, seed, form)
    plan = solve_problem(p, "relax")
    exact = solve_problem(p, "exact", options={"time_limit_s": 10.0})
    assert exact.info["optimal"]
    info = plan.info
    assert info["bound_s"] <= exact.plan_time_s + 1e-6 <= plan.plan_time_s + 2e-6
    assert info["gap"] == pytest.approx((plan.plan_time_s - info["bound_s"]) / plan.plan_time_s)
    assert info["optimal"] == (info["gap"] <= 1e-6)
    if info["optimal"]:
        assert plan.plan_time_s == pytest.approx(exact.plan_time_s, rel=1e-6)


def test_relax_is_the_relaxation_itself_when_its_chains_fit():
    hits = 0
    for seed in range(12):
        p = problem_of(20, 4, seed)
        succ, bound = relaxed_successors(p, fit_pairs=True)
        plan = solve_problem(p, "relax")
        if plan.info["repairs"] == 0 and plan.info["cuts"] == 0:
            hits += 1
            assert plan.info["optimal"] and plan.plan_time_s == pytest.approx(bound)
    assert hits >= 3


def test_pair_fit_bound_is_at_least_the_plain_relaxation_bound():
    for seed in range(6):
        p = problem_of(40, 8, seed)
        assert relaxed_successors(p, fit_pairs=True)[1] >= relaxed_successors(p)[1] - 1e-9


def test_cut_chain_is_the_best_split_by_brute_force():
    rng = np.random.default_rng(0)
    for trial in range(40):
        p = problem_of(30, 8, trial % 5)
        model = arc_model(p)
        length = int(rng.integers(2, 9))
        chain = [int(x) for x in rng.permutation(p.m)[:length]]
        w_max = float(p.weights[chain].sum()) * float(rng.uniform(0.3, 1.1))
        if p.weights[chain].max() > w_max:
            continue
        best = np.inf
        for cuts in itertools.product([False, True], repeat=length - 1):
            parts, start = [], 0
            for k, cut in enumerate(cuts, start=1):
                if cut:
                    parts.append(chain[start:k])
                    start = k
            parts.append(chain[start:])
            if all(p.weights[s].sum() <= w_max + 1e-9 for s in parts):
                best = min(best, sum(model.cost[a, b] for s in parts for a, b in zip(s, s[1:], strict=False)))
        stacks = cut_chain(chain, p.weights, w_max, model)
        assert [x for s in stacks for x in s] == chain
        assert all(p.weights[s].sum() <= w_max + 1e-9 for s in stacks)
        assert sum(model.cost[a, b] for s in stacks for a, b in zip(s, s[1:], strict=False)) == pytest.approx(best)


def test_more_dives_and_search_never_plan_worse_and_stay_deterministic():
    for seed in range(6):
        p = problem_of(50, 8, seed)
        one = solve_problem(p, "relax", options={"dives": 1})
        four = solve_problem(p, "relax", options={"dives": 4, "max_assignments": 1000})
        searched = solve_problem(p, "relax", options={"dives": 4, "max_assignments": 1000, "search": 5})
        assert four.plan_time_s <= one.plan_time_s + 1e-9
        assert searched.plan_time_s <= four.plan_time_s + 1e-9
        assert solve_problem(p, "relax", seed=7, options={"dives": 4, "max_assignments": 1000}).groups == four.groups
        capped = solve_problem(p, "relax", options={"dives": 4, "max_assignments": 3})
        assert capped.info["assignments"] <= max(3, one.info["assignments"]) + 1


def test_children_kept_aside_are_solved_only_when_a_later_dive_needs_them():
    # n=100 H=8 seeds 2, 3, 4, 7: the first dive repairs so long that it uses up a budget of 12
    for seed in (2, 3, 4, 7):
        p = problem_of(100, 8, seed)
        one = solve_problem(p, "relax", options={"dives": 1})
        four = solve_problem(p, "relax", options={"dives": 4, "max_assignments": 12})
        assert four.info["assignments"] >= 12
        assert four.info["solved"] == one.info["assignments"] < four.info["assignments"]
        assert four.groups == one.groups
    p = problem_of(50, 8, 0)  # a short first dive: the next dive needs the children, so they are solved
    four = solve_problem(p, "relax", options={"dives": 4, "max_assignments": 12})
    assert solve_problem(p, "relax", options={"dives": 1}).info["assignments"] < four.info["solved"] <= four.info["assignments"]


def _eager_repaired_plan(problem, model, rounds, forbid, dives, max_assignments):
    """The search with every child solved as soon as it is kept (the plan the lazy search must equal)."""
    import heapq

    from tamp.grouping.relax import arc_cost_of, decode_successors
    from tamp.grouping.relaxation import assign, first_overweight_arcs, initial_relaxation

    gain, forbidden, succ, _ = initial_relaxation(problem, fit_pairs=True)
    other = "first" if forbid == "cuts" else "cuts"
    best, aside, start, pushed, solved = None, [], (forbidden, succ, 0), 0, 1
    for dive in range(dives):
        if start is None:
            break
        forbidden, succ, depth = start
        while True:
            groups, overweight, cut_arcs = decode_successors(problem, succ, model)
            t = arc_cost_of(succ, model, cut_arcs)
            if best is None or t < best[0] - 1e-12:
                best = (t, groups)
            if not overweight or depth >= rounds:
                break
            if dive + 1 < dives and solved < max_assignments:
                alt = forbidden.copy()
                for a, b in first_overweight_arcs(problem, succ) if other == "first" else cut_arcs:
                    alt[a, b] = True
                alt_succ = assign(problem, gain, alt)
                solved += 1
                pushed += 1
                value = float(gain[np.flatnonzero(alt_succ >= 0), alt_succ[alt_succ >= 0]].sum())
                heapq.heappush(aside, (-value, pushed, alt, alt_succ, depth + 1))
            for a, b in cut_arcs if forbid == "cuts" else first_overweight_arcs(problem, succ):
                forbidden[a, b] = True
            succ = assign(problem, gain, forbidden)
            solved += 1
            depth += 1
        start = None
        if aside and solved < max_assignments:
            _, _, forbidden, succ, depth = heapq.heappop(aside)
            start = (forbidden, succ, depth)
    return best[1], solved


@pytest.mark.parametrize(("n", "seeds"), [(50, range(6)), (100, range(4))])
def test_lazy_children_give_the_plans_of_eager_ones(n, seeds):
    from tamp.grouping.bounds import arc_model
    from tamp.grouping.relax import repaired_plan

    for seed in seeds:
        p = problem_of(n, 8, seed)
        model = arc_model(p)
        for dives, budget, forbid in [(4, 40, "cuts"), (4, 12, "first"), (3, 1000, "cuts")]:
            groups, stats, _ = repaired_plan(p, model, 200, forbid, dives, budget)
            eager_groups, eager_solved = _eager_repaired_plan(p, model, 200, forbid, dives, budget)
            assert groups == eager_groups
            assert stats["assignments"] == eager_solved and stats["solved"] <= eager_solved


def test_repairs_by_cuts_beat_the_first_overweight_rule_on_average():
    problems = [problem_of(50, 8, seed) for seed in range(10)]
    cuts = np.mean([solve_problem(p, "relax", options={"dives": 1}).plan_time_s for p in problems])
    first = np.mean([solve_problem(p, "relax", options={"dives": 1, "forbid": "first"}).plan_time_s for p in problems])
    assert cuts < first


def test_lagrangian_bound_is_at_least_the_assignment_bound():
    p = problem_of(50, 6, 1)
    plain = solve_problem(p, "relax")
    strong = solve_problem(p, "relax", options={"bound": "lagrangian"})
    assert strong.groups == plain.groups
    assert plain.info["bound_s"] - 1e-9 <= strong.info["bound_s"] <= strong.plan_time_s + 1e-9


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=random_dag_scenes(extent=5.0))
def test_tail_exchange_keeps_plans_valid_and_never_slower(scene):
    p = GroupingProblem(scene, get_relations(scene, "file"))
    start = [[i] for i in range(p.m)]
    groups, moves = improve_by_tail_exchange(p, start, arc_model(p), max_passes=20)
    check_groups(p, groups)
    assert p.plan_time(groups) <= p.plan_time(start) + 1e-9
    assert (moves > 0) == (p.plan_time(groups) < p.plan_time(start) - 1e-9)


@pytest.mark.parametrize(("options", "match"), [({"dives": 0}, "dives"), ({"max_assignments": 0}, "max_assignments"), ({"bound": "tight"}, "bound"),
                                                ({"forbid": "all"}, "forbid"), ({"repair_rounds": -1}, "repair_rounds"),
                                                ({"rounds": 3}, "unknown")])
def test_bad_options_are_input_errors(options, match):
    with pytest.raises(TampInputError, match=match):
        solve_problem(problem_of(9, 4, 0), "relax", options=options)


def test_group_cli_runs_relax_and_reports_the_certificate(tmp_path, capsys):
    p = problem_of(20, 6, 5)
    scene_file = tmp_path / "scene.json"
    save_scene(p.scene, scene_file)
    assert main(["group", str(scene_file), "--method", "relax", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "relax"
    assert {"bound_s", "gap", "optimal"} <= set(out["info"])
    assert out["info"]["bound_s"] <= out["plan_time_s"] + 1e-9


@pytest.mark.parametrize("name", ["demo_6", "demo_9"])
def test_default_method_plans_the_builtin_scenes_optimally(name):
    from pathlib import Path

    from tamp.grouping import DEFAULT_METHOD, plan_groups
    from tamp.scene import load_scene

    scene = load_scene(Path(__file__).resolve().parents[2] / "scenes" / "builtin" / f"{name}.json")
    relations = get_relations(scene)
    plan = plan_groups(scene, relations, DEFAULT_METHOD)
    exact = plan_groups(scene, relations, "exact")
    assert DEFAULT_METHOD == "relax" and exact.info["optimal"]
    assert plan.plan_time_s == pytest.approx(exact.plan_time_s, rel=1e-9)
