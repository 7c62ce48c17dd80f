"""Straight-line Cartesian approach/retreat through IK: on the line, few waypoints, explicit failures."""

import numpy as np
import pytest

from robots.config import arm_limits
from tamp.motion.cartesian import cartesian_path, interpolate_pose, pose_error
from tamp.motion.planning import NoPathError, UnreachablePoseError
from tamp.motion.timing import time_stop_at_waypoints

LIM = arm_limits()
BOUNDS = (LIM.position_min, LIM.position_max)


def distance_to_line(p, a, b):
    d = b - a
    s = np.clip((p - a) @ d / (d @ d), 0, 1)
    return float(np.linalg.norm(p - (a + s * d)))


def test_pose_interpolation_ends_and_midpoint():
    a = np.eye(4)
    b = np.eye(4)
    b[:3, :3] = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]])  # 90 degrees about z
    b[:3, 3] = (0.2, 0, 0)
    assert pose_error(interpolate_pose(a, b, 0.0), a) == pytest.approx((0, 0), abs=1e-12)
    assert pose_error(interpolate_pose(a, b, 1.0), b) == pytest.approx((0, 0), abs=1e-9)
    mid = interpolate_pose(a, b, 0.5)
    assert pose_error(mid, a) == pytest.approx((0.1, np.pi / 4), abs=1e-9)


def test_approach_stays_on_the_line_and_is_collision_free(panda_box):
    check = panda_box.checker()
    start = panda_box.ready
    pose = panda_box.fk(start)
    target = pose.copy()
    target[:3, 3] += (0.0, 0.1, -0.15)  # 18 cm down and sideways
    res = cartesian_path(start, target, panda_box.fk, panda_box.ik, check, BOUNDS, tolerance=0.002)
    pts = res.waypoints
    assert res.stats.planner == "cartesian" and 2 <= len(pts) < 10
    assert pose_error(panda_box.fk(pts[-1]), target)[0] < 1e-3
    traj = time_stop_at_waypoints(pts, LIM)
    a, b = pose[:3, 3], target[:3, 3]
    worst = max(distance_to_line(panda_box.fk(q)[:3, 3], a, b) for q in traj.q[::10])
    assert worst < 0.003  # tolerance 2 mm + IK residual
    assert all(check(q) for q in traj.q[::10])


def test_approach_into_the_box_is_blocked(panda_box):
    start = panda_box.ready
    target = panda_box.fk(start)
    target[:3, 3] += (0.3, 0.0, 0.0)  # straight into the box face at x = 0.54
    with pytest.raises(NoPathError, match="blocked"):
        cartesian_path(start, target, panda_box.fk, panda_box.ik, panda_box.checker(), BOUNDS)


def test_unreachable_pose_is_explicit(panda_box):
    start = panda_box.ready
    target = panda_box.fk(start)
    target[:3, 3] = (0.0, -1.5, 0.5)  # 1.5 m away: beyond the Panda's reach
    with pytest.raises(UnreachablePoseError) as err:
        cartesian_path(start, target, panda_box.fk, panda_box.ik, lambda q: True, BOUNDS)
    assert err.value.reason == "unreachable"
