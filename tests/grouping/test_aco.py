"""ACO grouping: valid partitions, determinism, quality against the heuristic and the optimum."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tamp.errors import TampInputError
from tamp.generator import generate_scene
from tamp.grouping import GroupingProblem, check_groups, solve_problem
from tamp.grouping.aco import groups_from_successors, improve, successors_from_groups
from tamp.grouping.bounds import arc_model
from tamp.relations import get_relations
from tamp.scene import scene_from_dict

from .dag_scenes import random_dag_scenes

FAST = {"iterations": 15, "ants": 8}


def scene_problem(n, height, seed) -> GroupingProblem:
    scene = generate_scene(n, height, seed)
    return GroupingProblem(scene, get_relations(scene))


def index_groups(problem, plan):
    index = problem.scene.index_of()
    return [[index[i] for i in g] for g in plan.groups]


@st.composite
def random_dag_problems(draw):
    """Problems on random acyclic support matrices, in either time form."""
    scene = draw(random_dag_scenes())
    return GroupingProblem(scene, get_relations(scene, "file"), draw(st.sampled_from(["table", "eq20"])))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=random_dag_problems(), seed=st.integers(0, 1000), seeded=st.booleans())
def test_aco_output_is_a_valid_partition(problem, seed, seeded):
    plan = solve_problem(problem, "aco", seed=seed, options={**FAST, "seed_heuristic": seeded})
    groups = index_groups(problem, plan)
    check_groups(problem, groups)
    assert plan.info["best_time_s"] == pytest.approx(problem.plan_time(groups))


@settings(max_examples=40, deadline=None)
@given(problem=random_dag_problems(), seed=st.integers(0, 1000))
def test_local_search_keeps_plans_valid_and_never_worse(problem, seed):
    start = index_groups(problem, solve_problem(problem, "random", seed=seed))
    model = arc_model(problem)
    better = improve(problem, model, start)
    check_groups(problem, better)
    assert problem.plan_time(better) <= problem.plan_time(start) + 1e-9


def test_successor_round_trip():
    groups = [[3, 0], [1], [4, 2, 5]]
    succ = successors_from_groups(6, groups)
    assert succ.tolist() == [-1, -1, 5, 0, 2, -1]
    assert sorted(groups_from_successors(succ)) == sorted(groups)


def test_deterministic_per_seed():
    problem = scene_problem(30, 7, 2)
    a = solve_problem(problem, "aco", seed=11, options={**FAST, "seed_heuristic": False})
    b = solve_problem(problem, "aco", seed=11, options={**FAST, "seed_heuristic": False})
    assert a.groups == b.groups and a.plan_time_s == b.plan_time_s


def test_beats_heuristic_on_average_and_never_beats_exact():
    aco, unseeded, heur, exact = [], [], [], []
    for seed in range(4):
        problem = scene_problem(30, 7, 100 + seed)
        heur.append(solve_problem(problem, "heuristic").plan_time_s)
        exact.append(solve_problem(problem, "exact").plan_time_s)
        aco.append(solve_problem(problem, "aco", seed=seed, options={"iterations": 30}).plan_time_s)
        # without the greedy start, the colony alone still finds better plans than the greedy
        unseeded.append(solve_problem(problem, "aco", seed=seed, options={"iterations": 30, "seed_heuristic": False}).plan_time_s)
    assert all(a <= h + 1e-9 for a, h in zip(aco, heur, strict=True))
    assert np.mean(aco) < np.mean(heur) and np.mean(unseeded) < np.mean(heur)
    assert all(a >= e - 1e-9 for a, e in zip(aco + unseeded, exact + exact, strict=True))


def test_finds_hand_made_optimum():
    # three 1 kg objects, two per stack: the optimum is [[0, 1], [2]] at 25 s (see test_exact)
    doc = {
        "format": "tamp-scene/1",
        "params": {"W_max": 2.0},
        "objects": [{"id": f"o{i}", "category": "thing", "position": [x, 0.0], "weight": 1.0} for i, x in enumerate([0.0, 1.0, 5.0])],
        "support": [[0, 1, 1], [0, 0, 1], [0, 0, 0]],
    }
    scene = scene_from_dict(doc)
    problem = GroupingProblem(scene, get_relations(scene, "file"))
    plan = solve_problem(problem, "aco", seed=0, options={**FAST, "seed_heuristic": False, "local_search": False})
    assert sorted(index_groups(problem, plan)) == [[0, 1], [2]]
    assert plan.plan_time_s == pytest.approx(25.0)


def test_info_reports_iterations_and_best_time():
    problem = scene_problem(20, 5, 1)
    plan = solve_problem(problem, "aco", seed=3, options={"iterations": 7, "ants": 5})
    assert plan.info["iterations"] == 7 and plan.info["ants"] == 5
    assert plan.info["best_time_s"] == pytest.approx(plan.plan_time_s)
    assert plan.info["best_time_s"] <= plan.info["first_best_time_s"] + 1e-9


@pytest.mark.parametrize(
    ("options", "match"),
    [({"antz": 3}, "unknown option"), ({"ants": 0}, ">= 1"), ({"rho": 1.5}, r"\[0, 1\]"), ({"beta": "high"}, "a number")],
)
def test_bad_options_are_input_errors(options, match):
    problem = scene_problem(8, 3, 0)
    with pytest.raises(TampInputError, match=match):
        solve_problem(problem, "aco", options=options)
