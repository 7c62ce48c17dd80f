"""Lower bounds on K and T, and the arc form of the time model they share with exact and aco."""

from dataclasses import replace

import numpy as np
import pytest

from tamp.generator import generate_scene
from tamp.grouping import GroupingProblem, solve_problem
from tamp.grouping.bounds import (
    arc_model,
    group_count_bound,
    group_count_bound_parts,
    lower_bounds,
    plan_time_bound,
)
from tamp.relations import get_relations
from tamp.scene import scene_from_dict


def make_problem(positions, weights, support, w_max=3.0) -> GroupingProblem:
    objects = [{"id": f"o{i}", "category": "thing", "position": list(p), "weight": w} for i, (p, w) in enumerate(zip(positions, weights, strict=True))]
    scene = scene_from_dict({"format": "tamp-scene/1", "params": {"W_max": w_max}, "objects": objects, "support": support})
    return GroupingProblem(scene, get_relations(scene, "file"))


def scene_problem(n, height, seed, time_form="table", **params) -> GroupingProblem:
    scene = generate_scene(n, height, seed)
    if params:
        scene = replace(scene, params=replace(scene.params, **params))
    return GroupingProblem(scene, get_relations(scene), time_form)


def index_groups(problem, plan):
    index = problem.scene.index_of()
    return [[index[i] for i in g] for g in plan.groups]


@pytest.mark.parametrize("time_form", ["table", "eq20"])
def test_arc_form_equals_plan_time(time_form):
    for seed in range(5):
        problem = scene_problem(25, 6, seed, time_form, C1=1.5, v1=0.8, v2=1.3)
        model = arc_model(problem)
        for method in ["standard", "random", "heuristic"]:
            groups = index_groups(problem, solve_problem(problem, method, seed=seed))
            assert model.time_of(groups) == pytest.approx(problem.plan_time(groups), rel=1e-12)


def test_star_counts_by_hand():
    # 0 carries 1, 2 or 3 (only one directly on top): matching 1 -> K >= 3; longest chain 2 -> K >= 2
    s = [[0, 1, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]
    problem = make_problem([(0, 0), (1, 0), (2, 0), (3, 0)], [0.5] * 4, s)
    assert group_count_bound_parts(problem) == {"matching": 3, "chain": 2, "weight": 1}
    assert group_count_bound(problem) == 3
    assert solve_problem(problem, "exact").n_groups == 3


def test_weight_and_chain_counts_by_hand():
    # a full chain of five 1 kg objects under W_max = 2: one chain, but at least ceil(5 / 2) = 3 stacks
    s = [[int(j > i) for j in range(5)] for i in range(5)]
    problem = make_problem([(i, 0) for i in range(5)], [1.0] * 5, s, w_max=2.0)
    assert group_count_bound_parts(problem) == {"matching": 1, "chain": 1, "weight": 3}
    bounds = lower_bounds(problem)
    exact = solve_problem(problem, "exact")
    assert bounds.n_groups == 3 == exact.n_groups
    assert bounds.plan_time_s <= exact.plan_time_s + 1e-9
    # the Lagrangian term lifts the time bound above the plain assignment bound here
    assert bounds.plan_time_s > bounds.parts["assignment_s"] + 1.0


def test_pairs_too_heavy_to_stack_do_not_count_as_arcs():
    problem = make_problem([(0, 0), (1, 0)], [1.5, 1.5], [[0, 1], [0, 0]], w_max=2.0)
    assert not arc_model(problem).useful.any()
    assert group_count_bound(problem) == 2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_time_bound_is_exact_without_weight_cap(seed):
    problem = scene_problem(30, 7, seed, W_max=100.0)
    exact = solve_problem(problem, "exact")
    assert exact.info["optimal"]
    assert plan_time_bound(problem) == pytest.approx(exact.plan_time_s, rel=1e-9)


@pytest.mark.parametrize(("n", "height", "seed"), [(30, 6, 0), (40, 7, 1), (50, 8, 2)])
def test_every_method_respects_the_bounds(n, height, seed):
    problem = scene_problem(n, height, seed)
    bounds = lower_bounds(problem)
    assert 1 <= bounds.n_groups <= problem.m
    for method in ["standard", "random", "heuristic", "aco", "exact"]:
        plan = solve_problem(problem, method, seed=seed, options={"iterations": 10} if method == "aco" else None)
        assert plan.n_groups >= bounds.n_groups, method
        assert plan.plan_time_s >= bounds.plan_time_s - 1e-6, method
    exact = solve_problem(problem, "exact")
    assert exact.info["bound_s"] >= bounds.plan_time_s - 1e-6


def test_bounds_are_tight_enough_to_be_useful():
    gaps = []
    for seed in range(3):
        problem = scene_problem(40, 7, 10 + seed)
        exact = solve_problem(problem, "exact")
        gaps.append(1 - lower_bounds(problem).plan_time_s / exact.plan_time_s)
    assert min(gaps) >= -1e-9 and np.mean(gaps) < 0.05
