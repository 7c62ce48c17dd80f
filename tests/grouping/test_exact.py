"""Exact (CP-SAT) grouping: matches brute force, never loses to other methods, reports honest gaps."""

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tamp.errors import TampInputError
from tamp.generator import generate_scene
from tamp.grouping import GroupingProblem, check_groups, solve_problem
from tamp.grouping.bounds import arc_model
from tamp.grouping.plan import InvalidPlanError
from tamp.relations import get_relations
from tamp.scene import scene_from_dict


def make_problem(positions, weights, support, w_max=3.0, time_form="table") -> GroupingProblem:
    objects = [
        {"id": f"o{i}", "category": "thing", "position": list(map(float, p)), "weight": float(w)}
        for i, (p, w) in enumerate(zip(positions, weights, strict=True))
    ]
    doc = {"format": "tamp-scene/1", "params": {"W_max": w_max}, "objects": objects, "support": [list(map(int, r)) for r in support]}
    scene = scene_from_dict(doc)
    return GroupingProblem(scene, get_relations(scene, "file"), time_form)


def set_partitions(items):
    if not items:
        yield []
        return
    first, rest = items[0], items[1:]
    for part in set_partitions(rest):
        for k in range(len(part)):
            yield part[:k] + [[first, *part[k]]] + part[k + 1 :]
        yield [[first], *part]


def brute_force(problem: GroupingProblem) -> tuple[float, list[list[int]]]:
    """Minimum plan_time over all partitions into stacks (every block in every valid order)."""
    orders: dict[frozenset, list[int] | None] = {}

    def stack_order(block):
        key = frozenset(block)
        if key not in orders:
            orders[key] = None
            for perm in itertools.permutations(block):
                try:
                    check_groups_subset(problem, list(perm))
                except InvalidPlanError:
                    continue
                if orders[key] is None or problem.plan_time([list(perm)]) < problem.plan_time([orders[key]]):
                    orders[key] = list(perm)
        return orders[key]

    best = (math.inf, [])
    for part in set_partitions(list(range(problem.m))):
        stacks = [stack_order(b) for b in part]
        if any(s is None for s in stacks):
            continue
        t = problem.plan_time(stacks)
        if t < best[0]:
            best = (t, stacks)
    return best


def check_groups_subset(problem, group):
    for a, b in zip(group, group[1:], strict=False):
        if not problem.support[a, b]:
            raise InvalidPlanError("S")
    if problem.weights[group].sum() > problem.params.W_max + 1e-9:
        raise InvalidPlanError("W")


def scene_problem(n, height, seed, **params) -> GroupingProblem:
    scene = generate_scene(n, height, seed)
    if params:
        scene = replace(scene, params=replace(scene.params, **params))
    return GroupingProblem(scene, get_relations(scene))


def exact_groups(problem, **options):
    plan = solve_problem(problem, "exact", seed=1, options=options)
    index = problem.scene.index_of()
    return [[index[i] for i in g] for g in plan.groups], plan


def test_hand_made_weight_cap_optimum():
    # 0 -> 1 -> 2 and 0 -> 2 allowed; at most two 1 kg objects per stack.
    problem = make_problem([(0, 0), (1, 0), (5, 0)], [1.0, 1.0, 1.0], [[0, 1, 1], [0, 0, 1], [0, 0, 0]], w_max=2.0)
    groups, plan = exact_groups(problem)
    # [[0, 1], [2]]: 3 * C1 + 1 + 3 * L1 = 25 s beats [[0, 2], [1]] (29 s) and [[1, 2], [0]] (28 s)
    assert sorted(groups) == [[0, 1], [2]]
    assert plan.plan_time_s == pytest.approx(25.0)
    assert plan.info["optimal"] and plan.info["objective_s"] == pytest.approx(25.0)
    # without the cap, one stack of all three: 3 + 5 + 7 = 15 s
    loose = make_problem([(0, 0), (1, 0), (5, 0)], [1.0, 1.0, 1.0], [[0, 1, 1], [0, 0, 1], [0, 0, 0]], w_max=3.0)
    groups, plan = exact_groups(loose)
    assert groups == [[0, 1, 2]] and plan.plan_time_s == pytest.approx(15.0)


@st.composite
def small_problems(draw):
    m = draw(st.integers(1, 7))
    order = draw(st.permutations(range(m)))
    s = np.zeros((m, m), dtype=int)
    for a in range(m):
        for b in range(a + 1, m):
            s[order[a], order[b]] = draw(st.booleans())
    w_max = draw(st.sampled_from([1.0, 1.5, 3.0]))
    weights = [draw(st.sampled_from([0.2, 0.35, 0.5, 0.8, 1.0])) for _ in range(m)]
    positions = [(draw(st.floats(0, 8)), draw(st.floats(0, 8))) for _ in range(m)]
    form = draw(st.sampled_from(["table", "eq20"]))
    return make_problem(positions, weights, s, w_max=w_max, time_form=form)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=small_problems())
def test_exact_matches_brute_force(problem):
    best, _ = brute_force(problem)
    groups, plan = exact_groups(problem)
    check_groups(problem, groups)
    assert plan.plan_time_s == pytest.approx(best, rel=1e-9, abs=1e-9)
    assert plan.info["optimal"]
    assert plan.info["bound_s"] <= best + 1e-9
    assert plan.info["objective_s"] == pytest.approx(problem.plan_time(groups), abs=1e-12)


def test_coarse_cost_scale_keeps_bound_valid():
    # integer-second costs: rounding errors of up to 0.5 s per arc must show in the bound, not hide
    problem = make_problem(
        [(0, 0), (0.4, 0.3), (2.2, 1.7), (3.1, 0.2), (0.9, 2.6), (2.7, 2.9)],
        [0.5] * 6,
        [[0, 1, 1, 0, 1, 0], [0, 0, 1, 1, 0, 1], [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 0, 0]],
        w_max=1.5,
    )
    best, _ = brute_force(problem)
    _, plan = exact_groups(problem, cost_scale=1.0)
    assert plan.info["bound_s"] <= best + 1e-9
    if plan.info["optimal"]:
        assert plan.plan_time_s == pytest.approx(best, rel=1e-6)
    else:
        assert plan.info["gap"] > 1e-6
    _, fine = exact_groups(problem)
    assert fine.info["optimal"] and fine.plan_time_s == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_exact_beats_every_other_method(seed):
    problem = scene_problem(30, 6, seed)
    groups, exact = exact_groups(problem)
    check_groups(problem, groups)
    assert exact.info["optimal"]
    assert exact.info["bound_s"] <= exact.plan_time_s
    for method in ["standard", "random", "heuristic", "aco"]:
        other = solve_problem(problem, method, seed=seed, options={"iterations": 10} if method == "aco" else None)
        assert exact.plan_time_s <= other.plan_time_s + 1e-9, method


def test_weight_cap_binds_on_generated_scene():
    capped = scene_problem(30, 7, 4, W_max=1.5)
    loose = scene_problem(30, 7, 4, W_max=100.0)
    groups_capped, plan_capped = exact_groups(capped)
    groups_loose, plan_loose = exact_groups(loose)
    assert plan_capped.info["load_constraints"] and not plan_loose.info["load_constraints"]
    assert plan_capped.info["optimal"] and plan_loose.info["optimal"]
    check_groups(capped, groups_capped)
    with pytest.raises(InvalidPlanError, match="W_max"):
        check_groups(capped, groups_loose)
    assert plan_capped.plan_time_s > plan_loose.plan_time_s + 1.0
    # without a binding cap the assignment relaxation is exact, so the cheap bound alone is tight
    assert plan_loose.info["bound_s"] == pytest.approx(plan_loose.plan_time_s, rel=1e-9)


def test_time_limit_reports_gap_honestly():
    problem = scene_problem(50, 8, 1)
    groups, quick = exact_groups(problem, time_limit_s=0.001)
    check_groups(problem, groups)
    info = quick.info
    assert not info["optimal"]
    assert info["status"] in ("FEASIBLE", "UNKNOWN")
    assert math.isfinite(info["gap"]) and 0 < info["gap"] < 1
    assert info["bound_s"] < info["objective_s"] == pytest.approx(quick.plan_time_s)
    heuristic = solve_problem(problem, "heuristic")
    assert quick.plan_time_s <= heuristic.plan_time_s + 1e-9  # warm start: never worse than its hint
    _, full = exact_groups(problem)
    assert full.info["optimal"]
    assert info["bound_s"] <= full.plan_time_s + 1e-9 <= quick.plan_time_s + 2e-9


def test_deterministic_and_info_consistent():
    problem = scene_problem(40, 7, 3)
    a, plan_a = exact_groups(problem, seed=7)
    b, plan_b = exact_groups(problem, seed=7)
    assert a == b
    info = plan_a.info
    assert set(info) >= {"optimal", "status", "objective_s", "bound_s", "gap", "solve_time_s"}
    assert info["objective_s"] == pytest.approx(plan_a.plan_time_s)
    assert info["objective_s"] == pytest.approx(arc_model(problem).time_of(a), rel=1e-12)
    assert info["gap"] == pytest.approx((info["objective_s"] - info["bound_s"]) / info["objective_s"])


def test_without_hint_still_optimal():
    problem = scene_problem(30, 8, 5)
    _, hinted = exact_groups(problem)
    _, cold = exact_groups(problem, hint=False)
    assert cold.info["optimal"] and cold.plan_time_s == pytest.approx(hinted.plan_time_s, rel=1e-9)


@pytest.mark.parametrize(
    ("options", "match"),
    [({"time_limit": 1}, "unknown option"), ({"time_limit_s": 0}, "must be > 0"), ({"workers": "two"}, "integer"), ({"hint": 1}, "true or false")],
)
def test_bad_options_are_input_errors(options, match):
    problem = scene_problem(8, 3, 0)
    with pytest.raises(TampInputError, match=match):
        solve_problem(problem, "exact", options=options)


def _generated(n, h, seed):
    scene = generate_scene(n, h, seed)
    return GroupingProblem(scene, get_relations(scene))


def test_warm_start_from_relax_stops_once_the_bound_proves_the_incumbent():
    stopped = 0
    for seed in range(6):
        p = _generated(30, 6, seed)
        relax = solve_problem(p, "relax")
        warm = solve_problem(p, "exact", options={"time_limit_s": 20.0})
        assert warm.info["hint_from"] == "relax"
        assert warm.plan_time_s <= relax.plan_time_s + 1e-6
        if relax.info["optimal"]:  # the hint itself meets the bound: the first incumbent ends the search
            assert warm.info["stopped_at_bound"] and warm.info["solutions"] == 1 and warm.info["optimal"]
            stopped += 1
    assert stopped >= 2


def test_time_to_target_is_recorded_only_when_an_incumbent_reaches_it():
    p = _generated(30, 6, 1)
    relax = solve_problem(p, "relax")
    cold = solve_problem(p, "exact", options={"hint": False, "target_s": relax.plan_time_s, "time_limit_s": 20.0})
    assert cold.info["hint_from"] is None
    assert cold.info["optimal"] and cold.info["time_to_target_s"] is not None
    assert 0.0 <= cold.info["time_to_target_s"] <= cold.info["solve_time_s"] + 1e-6
    unreachable = solve_problem(p, "exact", options={"target_s": 0.5 * relax.info["bound_s"], "time_limit_s": 20.0})
    assert unreachable.info["time_to_target_s"] is None


def test_hint_from_must_be_a_known_method():
    with pytest.raises(TampInputError, match="hint_from"):
        solve_problem(_generated(9, 4, 0), "exact", options={"hint_from": "aco"})
