"""Every grouping method returns a valid partition into stacks (property test over scenes)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tamp.generator import generate_scene
from tamp.grouping import GroupingProblem, check_groups, plan_groups, solve_problem
from tamp.grouping.plan import InvalidPlanError
from tamp.relations import get_relations
from tamp.scene import scene_from_dict

from .dag_scenes import random_dag_scenes

CHEAP = ["standard", "random", "heuristic", "relax"]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 40), height=st.integers(1, 8), seed=st.integers(0, 10_000), method=st.sampled_from(CHEAP))
def test_generated_scenes_give_valid_partitions(n, height, seed, method):
    height = min(height, n)
    scene = generate_scene(n, height, seed)
    problem = GroupingProblem(scene, get_relations(scene))
    plan = solve_problem(problem, method, seed=seed)
    index = scene.index_of()
    check_groups(problem, [[index[i] for i in g] for g in plan.groups])
    assert plan.plan_time_s == pytest.approx(problem.plan_time([[index[i] for i in g] for g in plan.groups]))


@settings(max_examples=60, deadline=None)
@given(scene=random_dag_scenes(extent=5.0), method=st.sampled_from(CHEAP), seed=st.integers(0, 100))
def test_arbitrary_support_matrices_give_valid_partitions(scene, method, seed):
    problem = GroupingProblem(scene, get_relations(scene, "file"))
    plan = solve_problem(problem, method, seed=seed)
    index = scene.index_of()
    check_groups(problem, [[index[i] for i in g] for g in plan.groups])


def test_check_groups_rejects_each_violation():
    scene = generate_scene(12, 4, 3)
    problem = GroupingProblem(scene, get_relations(scene))
    s = problem.support
    a, b = map(int, np.argwhere(s)[0])
    rest = [[i] for i in range(problem.m) if i not in (a, b)]
    check_groups(problem, [[a, b], *rest])
    with pytest.raises(InvalidPlanError, match="cannot support"):
        check_groups(problem, [[b, a], *rest])
    with pytest.raises(InvalidPlanError, match="in no group"):
        check_groups(problem, rest)
    with pytest.raises(InvalidPlanError, match="and group"):
        check_groups(problem, [[a, b], [a], *rest])


def test_weight_cap_is_respected():
    doc = {
        "format": "tamp-scene/1",
        "params": {"W_max": 1.0},
        "objects": [{"id": f"o{i}", "category": "x", "position": [i, 0], "weight": 0.4} for i in range(3)],
        "support": [[0, 1, 1], [0, 0, 1], [0, 0, 0]],
    }
    scene = scene_from_dict(doc)
    plan = plan_groups(scene, get_relations(scene, "file"), "heuristic")
    assert sorted(len(g) for g in plan.groups) == [1, 2]


def test_heuristic_beats_random_and_standard_on_average():
    times = {m: [] for m in CHEAP}
    for seed in range(10):
        scene = generate_scene(30, 6, seed)
        rel = get_relations(scene)
        for m in CHEAP:
            times[m].append(plan_groups(scene, rel, m, seed=seed).plan_time_s)
    assert np.mean(times["heuristic"]) < np.mean(times["random"]) < np.mean(times["standard"])


def test_random_is_deterministic_per_seed():
    scene = generate_scene(30, 6, 5)
    rel = get_relations(scene)
    assert plan_groups(scene, rel, "random", seed=4).groups == plan_groups(scene, rel, "random", seed=4).groups
