"""OMPL planning: straight line first, planner around obstacles, explicit failures, SE(2) bases."""

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robots.config import arm_limits
from tamp.motion.planning import (
    InvalidGoalError,
    InvalidStartError,
    NoPathError,
    first_invalid_on_path,
    plan_base_path,
    plan_joint_path,
    seed_planners,
)

LIM = arm_limits()
BOUNDS = (LIM.position_min, LIM.position_max)
MID = (LIM.position_min + LIM.position_max) / 2
START = MID + np.array([-1.5, 0, 0, 0, 0, 0, 0])
GOAL = MID + np.array([1.5, 0, 0, 0, 0, 0, 0])


def ball_obstacle(centre: np.ndarray, radius: float):
    def is_valid(q: np.ndarray) -> bool:
        return bool(np.linalg.norm(q - centre) > radius)

    return is_valid


@pytest.fixture(scope="module", autouse=True)
def seeded():
    seed_planners(12345)


def test_free_straight_line_is_used_directly():
    res = plan_joint_path(START, GOAL, lambda q: True, BOUNDS)
    assert res.stats.straight_line and res.waypoints.shape == (2, 7)
    assert np.array_equal(res.waypoints[0], START) and np.array_equal(res.waypoints[-1], GOAL)


@pytest.mark.parametrize("planner", ["RRTConnect", "BITstar", "PRM"])
def test_plan_around_an_obstacle_is_free_when_rechecked_densely(planner):
    # plan with a margin of half the checking resolution, re-check the real obstacle densely
    is_valid, padded = ball_obstacle(MID, 0.8), ball_obstacle(MID, 0.81)
    assert first_invalid_on_path(np.stack([START, GOAL]), is_valid, 0.005) is not None
    limit = 0.2 if planner != "RRTConnect" else 1.0
    res = plan_joint_path(START, GOAL, padded, BOUNDS, planner=planner, time_limit=limit, resolution=0.02)
    assert not res.stats.straight_line and res.stats.planner == planner
    assert len(res.waypoints) >= 3
    assert np.allclose(res.waypoints[0], START) and np.allclose(res.waypoints[-1], GOAL)
    # the planner checked at 0.02 rad; re-check at 0.002 rad
    assert first_invalid_on_path(res.waypoints, is_valid, 0.002) is None
    assert all(LIM.contains(q) for q in res.waypoints)
    assert res.stats.checks > 0 and res.stats.solve_s > 0


def test_invalid_goal_and_start_are_explicit():
    is_valid = ball_obstacle(GOAL, 0.1)
    with pytest.raises(InvalidGoalError) as err:
        plan_joint_path(START, GOAL, is_valid, BOUNDS)
    assert err.value.reason == "invalid_goal"
    with pytest.raises(InvalidStartError, match="in collision"):
        plan_joint_path(GOAL, START, is_valid, BOUNDS)
    outside = GOAL.copy()
    outside[3] = 0.5  # joint 4 above its -0.0698 bound
    with pytest.raises(InvalidGoalError, match="outside the bounds"):
        plan_joint_path(START, outside, lambda q: True, BOUNDS)


def test_unreachable_goal_gives_no_path_not_an_approximate_one():
    def is_valid(q: np.ndarray) -> bool:  # the goal sits inside a closed shell
        r = np.linalg.norm(q - GOAL)
        return bool(not 0.2 < r < 0.4)

    with pytest.raises(NoPathError) as err:
        plan_joint_path(START, GOAL, is_valid, BOUNDS, time_limit=0.05, attempts=2)
    assert err.value.reason == "no_path" and err.value.attempts == 2
    assert "no exact path" in str(err.value)


def test_second_goal_is_used_when_the_first_is_invalid():
    other = MID + np.array([1.2, 0.3, 0, 0, 0, 0, 0])
    res = plan_joint_path(START, [GOAL, other], ball_obstacle(GOAL, 0.1), BOUNDS)
    assert res.stats.goal_index == 1 and np.allclose(res.waypoints[-1], other)


@pytest.mark.parametrize("mode", ["fast", "max", "none"])
def test_every_simplification_mode_keeps_the_path_free(mode):
    is_valid, padded = ball_obstacle(MID, 0.8), ball_obstacle(MID, 0.81)
    res = plan_joint_path(START, GOAL, padded, BOUNDS, simplify=mode, resolution=0.02)
    assert first_invalid_on_path(res.waypoints, is_valid, 0.002) is None
    assert (res.stats.simplify_s == 0.0) == (mode == "none")
    # a shortcut path around a ball is short: well under twice the straight-line distance
    if mode != "none":
        assert res.length < 1.6 * np.linalg.norm(GOAL - START)
    with pytest.raises(ValueError, match="fast"):
        plan_joint_path(START, GOAL, padded, BOUNDS, simplify="best")


def test_unknown_planner_is_rejected():
    with pytest.raises(ValueError, match="RRTConnect"):
        plan_joint_path(START, GOAL, ball_obstacle(MID, 0.8), BOUNDS, planner="Dijkstra")


def test_se2_base_path_goes_around_a_box():
    def box(margin: float):  # a 2 x 1 m box centred at the origin, robot radius 0.3
        return lambda s: bool(not (abs(s[0]) < 1.3 + margin and abs(s[1]) < 0.8 + margin))

    is_valid = box(0.0)
    start, goal = np.array([-2.5, 0.0, 0.0]), np.array([2.5, 0.0, 3.0])
    res = plan_base_path(start, goal, box(0.01), ((-4, 4), (-3, 3)), time_limit=1.0, resolution=0.02)
    assert not res.stats.straight_line
    pts = res.waypoints
    assert np.allclose(pts[0], start) and np.allclose(pts[-1, :2], goal[:2])
    assert np.isclose(np.cos(pts[-1, 2]), np.cos(3.0)) and np.isclose(np.sin(pts[-1, 2]), np.sin(3.0))
    assert np.all(np.abs(np.diff(pts[:, 2])) <= np.pi + 1e-9)  # yaw unwrapped
    assert first_invalid_on_path(pts, is_valid, 0.002) is None



def test_se2_yaw_starts_at_the_real_start_and_stays_inside_the_joint_limits():
    free = lambda s: True  # noqa: E731
    lo, hi = -2 * np.pi, 2 * np.pi
    start = np.array([0.0, 0.0, 5.9])  # a joint value past +pi (e.g. after a turn), inside +-2 pi
    res = plan_base_path(start, np.array([1.0, 0.0, -0.5]), free, ((-4, 4), (-3, 3)), yaw_bounds=(lo, hi))
    pts = res.waypoints
    np.testing.assert_array_equal(pts[0], start)  # no jump of a whole turn at the start
    assert np.all(np.abs(np.diff(pts[:, 2])) <= np.pi + 1e-9)
    assert np.isclose(np.cos(pts[-1, 2]), np.cos(-0.5)) and np.isclose(np.sin(pts[-1, 2]), np.sin(-0.5))
    assert lo <= pts[:, 2].min() and pts[:, 2].max() <= hi
    assert pts[-1, 2] == pytest.approx(-0.5 + 2 * np.pi)  # the short turn (-0.1 rad), not -6.4 rad
    # +0.98 rad would pass +2 pi: the path turns the long way round instead, never past the limit
    pts = plan_base_path(start, np.array([1.0, 0.0, 0.6]), free, ((-4, 4), (-3, 3)), yaw_bounds=(lo, hi)).waypoints
    np.testing.assert_array_equal(pts[0], start)
    assert pts[-1, 2] == pytest.approx(0.6) and pts[:, 2].max() <= hi
    with pytest.raises(InvalidStartError):
        plan_base_path(np.array([0.0, 0.0, 7.0]), np.zeros(3), free, ((-4, 4), (-3, 3)), yaw_bounds=(lo, hi))


_DETERMINISM = """
import json, numpy as np
from tamp.motion.planning import plan_joint_path
from robots.config import arm_limits
L = arm_limits(); mid = (L.position_min + L.position_max) / 2
ok = lambda q: bool(np.linalg.norm(q - mid) > 0.8)
d = np.zeros(7); d[0] = 1.5
plan = lambda **seed: plan_joint_path(mid - d, mid + d, ok, (L.position_min, L.position_max), **seed).waypoints.tolist()
out = [plan(seed=77), plan(), plan(seed=77)]
print(json.dumps(out))
"""


def test_same_seed_same_paths_across_processes():
    runs = [subprocess.run([sys.executable, "-c", _DETERMINISM], capture_output=True, text=True, check=True)
            for _ in range(2)]
    first, second = (json.loads(r.stdout) for r in runs)
    assert first == second
    assert first[0] != first[1]  # a plan without a seed goes on with the stream
    assert first[2] == first[0]  # seeding again starts the stream again


_LOADED = """
import json, sys, time, numpy as np
from tamp.motion.planning import plan_joint_path, NoPathError
from robots.config import arm_limits
L = arm_limits(); mid = (L.position_min + L.position_max) / 2
slow = float(sys.argv[1])
def ok(q):
    if slow:
        time.sleep(slow)  # a machine loaded so much that each check takes this long
    return bool(not 0.2 < np.linalg.norm(q - (mid + d)) < 0.4)  # the goal inside a closed shell
d = np.zeros(7); d[0] = 1.5
try:
    plan_joint_path(mid - d, mid + d, ok, (L.position_min, L.position_max), seed=77, time_limit=0.02, attempts=2)
except NoPathError as e:
    print(json.dumps(e.checks))
"""


def test_planning_budget_counts_checks_not_seconds_so_a_loaded_machine_gives_the_same_outcome():
    from tamp.motion.planning import CHECKS_PER_SECOND

    quiet, loaded = (json.loads(subprocess.run([sys.executable, "-c", _LOADED, s], capture_output=True, text=True,
                                               check=True).stdout) for s in ("0", "0.0002"))
    assert quiet == loaded  # the same search, however long each check took
    assert quiet >= 0.02 * 3 * CHECKS_PER_SECOND  # 1x then 2x the budget was searched


def test_a_base_that_ended_on_its_yaw_limit_can_drive_again():
    # a drive to yaw 2 pi left the base reading 2 pi + 3e-9 (generated scene n9 H5 seed 8305): every
    # later drive was refused as an invalid start
    lo, hi = -2 * np.pi, 2 * np.pi
    start = np.array([0.0, 0.0, hi + 3e-9])
    pts = plan_base_path(start, np.array([1.0, 0.0, -0.2]), lambda s: True, ((-4, 4), (-3, 3)),
                         yaw_bounds=(lo, hi)).waypoints
    assert pts[0, 2] == hi and pts[:, 2].max() <= hi
    assert pts[-1, 2] == pytest.approx(-0.2 + 2 * np.pi)
    with pytest.raises(InvalidStartError):  # a real violation is still refused
        plan_base_path(np.array([0.0, 0.0, hi + 1e-3]), np.zeros(3), lambda s: True, ((-4, 4), (-3, 3)),
                       yaw_bounds=(lo, hi))


def test_a_start_a_hair_past_a_joint_limit_is_planned_from_the_limit():
    # after a physics lift joint 7 read a hair past -2.8973 and every later arm motion was refused
    # (generated scene n12 H4 seed 9232)
    start = GOAL.copy()
    start[6] = BOUNDS[0][6] - 1e-6
    res = plan_joint_path(start, START, lambda q: True, BOUNDS)
    assert res.waypoints[0][6] == BOUNDS[0][6] and np.all(res.waypoints >= BOUNDS[0])
    start[6] = BOUNDS[0][6] - 0.01  # really outside: refused
    with pytest.raises(InvalidStartError, match="outside the bounds"):
        plan_joint_path(start, START, lambda q: True, BOUNDS)


@given(st.integers(min_value=1, max_value=300))
def test_coarse_to_fine_orders_every_index_once_the_ends_first(n):
    from tamp.motion.planning import coarse_to_fine

    order = coarse_to_fine(n)
    assert sorted(order) == list(range(n))
    assert order[0] == 0
    if n > 2:  # the first checks spread over the path: the first four indices split it into pieces
        first = sorted(order[:4])
        assert max(np.diff([*first, n])) <= n // 2 + 1


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=5),
       st.floats(-1.2, 1.2), st.floats(0.05, 0.5))
def test_path_is_free_agrees_with_the_first_invalid_state(points, wall, radius):
    """The same states, checked in another order: free exactly when no first invalid state exists."""
    from tamp.motion.planning import path_is_free

    path = np.array(points, dtype=float)
    calls = {"seq": 0, "c2f": 0}

    def valid(key):
        def check(q):
            calls[key] += 1
            return bool(np.hypot(q[0] - wall, q[1]) > radius)
        return check

    first = first_invalid_on_path(path, valid("seq"), 0.01)
    assert path_is_free(path, valid("c2f"), 0.01) == (first is None)
