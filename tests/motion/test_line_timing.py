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

    # a resolution far below the curve's distance from the checked dense segments: re-checked
    traj = time_along_line(path.dense, path.waypoints, LIM, on_line, valid if refuse == "collision" else None,
                           resolution=1e-7)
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


def test_an_exported_line_re_timed_slower_stays_on_the_line(panda_box, tmp_path):
    """``tamp export --speed-scale`` replays an exported line-timed motion as the same curve, slower
    (it does not pass through its reduced waypoints, so there are no via velocities to re-blend
    with): within the scaled limits and the tool still on the line."""
    from tamp.motion.export import MotionSegment, export_motion
    from tamp.motion.retime import path_deviation, retime
    from tamp.motion.trajectory_file import read_trajectory_file

    path, pose, target = _line(panda_box)
    on_line = line_check(pose, target, panda_box.fk)
    traj = time_along_line(path.dense, path.waypoints, LIM, on_line, panda_box.checker())
    assert traj.timing == BLENDED
    export_motion([MotionSegment("approach", traj, LIM)], tmp_path, formats=("json",))
    loaded = read_trajectory_file(tmp_path / "000_approach.json")
    out, slow = retime(loaded, loaded.header.get("timing", BLENDED), LIM, 0.5)
    assert first_violation(out.q, out.dq, out.ddq, slow, out.dt) is None
    assert out.timing == BLENDED and not out.note  # the same curve in slow motion, not stops
    assert out.duration == pytest.approx(2 * traj.duration, abs=0.002)
    assert path_deviation(out.q, traj.q) < 1e-6
    assert all(on_line(q) for q in out.q[::5])


@pytest.mark.parametrize("turning", [False, True])
def test_line_check_accepts_poses_on_the_line_and_refuses_those_off_it(turning):
    from robots.kinematics import rot_z, transform
    from tamp.motion.cartesian import interpolate_pose

    start = transform(rot_z(0.3), (0.4, 0.1, 0.5))
    target = transform(rot_z(0.3 + (0.4 if turning else 0.0)), (0.4, 0.1, 0.3))
    on = interpolate_pose(start, target, 0.3)
    beside = on.copy()
    beside[0, 3] += 0.003  # 3 mm off the line
    twisted = on @ transform(rot_z(0.03))  # 0.03 rad off its orientation
    poses = [on, beside, twisted, start, target]
    check = line_check(start, target, lambda q: poses[int(q[0])])
    assert [check(np.array([k])) for k in range(len(poses))] == [True, False, False, True, True]


def test_samples_next_to_the_checked_dense_segments_are_not_checked_again(panda_box):
    """The dense points' segments were checked when the line was planned: a curve within
    NEAR_CHECKED x resolution of them is kept without asking ``is_valid`` again."""
    from tamp.motion.line_timing import NEAR_CHECKED
    from tamp.motion.retime import path_deviation

    path, pose, target = _line(panda_box)
    asked = {"n": 0}

    def refuse(q):
        asked["n"] += 1
        return False

    traj = time_along_line(path.dense, path.waypoints, LIM, line_check(pose, target, panda_box.fk), refuse)
    assert path_deviation(traj.q, path.dense) <= NEAR_CHECKED * 0.02
    assert traj.timing == BLENDED and asked["n"] == 0
