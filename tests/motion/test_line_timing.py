"""A Cartesian line timed through its dense IK points: on the line, inside the limits, faster than
stopping at its waypoints, and the stop timing (with the reason) whenever a check refuses it."""

import numpy as np
import pytest

from robots.config import arm_limits
from tamp.motion.cartesian import cartesian_path, line_check
from tamp.motion.limit_check import first_violation
from tamp.motion.line_timing import fit_line, time_along_line
from tamp.motion.pipeline import plan_timed_cartesian_motion
from tamp.motion.timing import time_stop_at_waypoints
from tamp.motion.trajectory import BLENDED, STOP_AT_WAYPOINTS

LIM = arm_limits()
BOUNDS = (LIM.position_min, LIM.position_max)


def _line(panda_box, offset=(0.0, 0.1, -0.15)):
    start = panda_box.ready
    pose = panda_box.fk(start)
    target = pose.copy()
    target[:3, 3] += offset
    path = cartesian_path(start, target, panda_box.fk, panda_box.ik, panda_box.checker(), BOUNDS)
    return path, pose, target


def test_the_fit_keeps_the_ends_and_reproduces_a_quintic_curve():
    u = np.linspace(0.0, 1.0, 15)
    curve = np.stack([0.3 + 0.5 * u - 0.4 * u**2 + 0.2 * u**5, -1.0 + 0.1 * u**3], axis=1)
    coef = fit_line(curve)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
    grid = arc / arc[-1]
    powers = np.stack([grid**i for i in range(len(coef))], axis=1)
    fitted = powers @ coef
    assert np.allclose(fitted[[0, -1]], curve[[0, -1]], atol=1e-12)  # the ends exactly
    assert np.abs(fitted - curve).max() < 2e-3  # a smooth curve through the points


def test_a_multi_waypoint_line_runs_through_without_stopping_and_stays_on_it(panda_box):
    path, pose, target = _line(panda_box)
    assert len(path.waypoints) >= 3 and path.dense is not None and len(path.dense) > len(path.waypoints)
    on_line = line_check(pose, target, panda_box.fk)
    check = panda_box.checker()
    traj = time_along_line(path.dense, path.waypoints, LIM, on_line, check)
    stop = time_stop_at_waypoints(path.waypoints, LIM)
    assert traj.timing == BLENDED and traj.note == ""
    assert traj.duration < stop.duration  # no stop on the way
    assert first_violation(traj.q, traj.dq, traj.ddq, LIM, traj.dt) is None
    assert np.allclose(traj.q[[0, -1]], path.waypoints[[0, -1]], atol=1e-12)
    assert all(on_line(q) for q in traj.q)  # every sample, not only the checked ones
    a, b = pose[:3, 3], target[:3, 3]
    d = b - a
    for q in traj.q[::5]:
        p = panda_box.fk(q)[:3, 3]
        s = np.clip((p - a) @ d / (d @ d), 0, 1)
        assert np.linalg.norm(p - (a + s * d)) < 1e-3  # well inside the line's 2 mm


@pytest.mark.parametrize("refuse", ["line", "collision"])
def test_a_refused_line_timing_falls_back_to_stopping_at_the_waypoints(panda_box, refuse):
    path, pose, target = _line(panda_box)
    on_line = line_check(pose, target, panda_box.fk, tolerance=1e-9) if refuse == "line" else (lambda q: True)
    calls = {"n": 0}

    def valid(q):  # the line itself was checked free; refuse the re-check's later samples
        calls["n"] += 1
        return calls["n"] < 3

    traj = time_along_line(path.dense, path.waypoints, LIM, on_line, valid if refuse == "collision" else None)
    stop = time_stop_at_waypoints(path.waypoints, LIM)
    assert traj.timing == STOP_AT_WAYPOINTS and traj.requested == BLENDED
    assert ("leaves the line" if refuse == "line" else "collides") in traj.note
    assert np.array_equal(traj.q, stop.q)


def test_planned_cartesian_motions_use_the_line_timing(panda_box):
    start = panda_box.ready
    target = panda_box.fk(start)
    target[:3, 3] += (0.0, 0.1, -0.15)
    m = plan_timed_cartesian_motion(start, target, panda_box.fk, panda_box.ik, panda_box.checker(), LIM)
    assert m.trajectory.timing == BLENDED
    assert m.trajectory.duration < time_stop_at_waypoints(m.path.waypoints, LIM).duration
