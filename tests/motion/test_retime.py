"""Re-timing keeps the path: stop-at-waypoint motions stay on their segments, blends are kept
only within PATH_TOLERANCE of the simulated blend, the scaled limits hold."""

import numpy as np
import pytest

from robots.config import arm_limits
from tamp.errors import TampInputError
from tamp.motion.export import MotionSegment, export_motion
from tamp.motion.limit_check import first_violation
from tamp.motion.retime import PATH_TOLERANCE, path_deviation, retime
from tamp.motion.timing import time_blended
from tamp.motion.trajectory_file import read_trajectory_file

LIM = arm_limits()
READY = np.array([0.0, -0.5, 0.0, -2.2, 0.0, 1.7, 0.785])
PATH = np.stack([READY, READY + [0.6, 0.3, 0, 0, 0, 0, 0], READY + [0.6, 0.6, 0.4, 0.2, 0, 0, 0.3]])


def test_path_deviation_is_the_distance_to_the_polyline():
    ref = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    assert path_deviation(np.array([[0.5, 0.0], [1.0, 0.5]]), ref) == pytest.approx(0.0, abs=1e-15)
    assert path_deviation(np.array([[0.5, 0.2], [1.3, 0.5]]), ref) == pytest.approx(0.3)


@pytest.fixture
def blended(tmp_path):
    traj = time_blended(PATH, LIM)
    assert traj.timing == "blended"
    export_motion([MotionSegment("transit", traj, LIM)], tmp_path, formats=("json",))
    return read_trajectory_file(tmp_path / "000_transit.json")


def test_a_slow_motion_blend_is_the_same_curve(blended):
    out, slow = retime(blended, "blended", LIM, 0.25)
    assert np.allclose(slow.velocity, 0.25 * LIM.velocity)
    assert out.timing == "blended" and not out.note
    assert path_deviation(out.q, blended.q) < PATH_TOLERANCE  # 3e-4 rad: only the 1 ms duration rounding differs
    assert out.duration == pytest.approx(4 * blended.duration, abs=0.01)
    assert first_violation(out.q, out.dq, out.ddq, slow, out.dt) is None


def test_a_blend_that_would_leave_the_simulated_curve_falls_back_to_the_segments(blended):
    out, other = retime(blended, "blended", LIM, 0.25, 1.0)  # same speed cut, full acceleration: another blend
    assert path_deviation(time_blended(PATH, other).q, blended.q) > 10 * PATH_TOLERANCE  # 0.035 rad
    assert out.timing == "stop_at_waypoints" and "leaves the simulated one" in out.note
    assert path_deviation(out.q, PATH) < 1e-12  # on the planned segments
    assert first_violation(out.q, out.dq, out.ddq, other, out.dt) is None


def test_stop_timing_stays_on_the_planned_segments(tmp_path):
    from tamp.motion.timing import time_stop_at_waypoints

    export_motion([MotionSegment("approach", time_stop_at_waypoints(PATH, LIM), LIM)], tmp_path)
    traj = read_trajectory_file(tmp_path / "000_approach.json")
    out, _ = retime(traj, "stop_at_waypoints", LIM, 0.3, 0.5)
    assert path_deviation(out.q, PATH) < 1e-12 and out.duration > traj.duration
    with pytest.raises(TampInputError, match="no planned waypoints"):
        retime(read_trajectory_file(tmp_path / "000_approach.csv"), "stop_at_waypoints", LIM, 0.5)


def test_a_motion_the_run_slowed_is_scaled_from_its_own_timing(tmp_path):
    """A drive the executor held below the robot's limits (a carried stack) stays that much slower."""
    from tamp.motion.retime import run_slowdown
    from tamp.motion.timing import time_stop_at_waypoints

    slowed = LIM.scaled(0.7)  # as if the run had timed it for a friction-held load
    # an export whose header lists the robot's limits (before slowed limits were recorded)
    export_motion([MotionSegment("transfer", time_stop_at_waypoints(PATH, slowed), LIM)], tmp_path)
    traj = read_trajectory_file(tmp_path / "000_transfer.json")
    assert run_slowdown(traj, "stop_at_waypoints", LIM) == pytest.approx(0.7, abs=0.01)
    out, used = retime(traj, "stop_at_waypoints", LIM, 0.5)
    assert out.duration == pytest.approx(2 * traj.duration, abs=0.01) and "slowed x0.7" in out.note
    assert np.all(np.abs(out.ddq).max(axis=0) <= np.abs(traj.ddq).max(axis=0) * 0.25 + 1e-9)
    out1, _ = retime(traj, "stop_at_waypoints", LIM, 1.0, 1.0)  # full scale: no faster than the run
    assert out1.duration >= traj.duration - 0.004


def test_a_motion_timed_within_recorded_slowed_limits_is_scaled_from_them(tmp_path):
    """A carry records the slowed limits it was timed within; re-timing starts from those (at
    S = 1 it reproduces the run's timing; never faster), whatever its duration suggests."""
    from tamp.motion.retime import timed_within
    from tamp.motion.timing import time_stop_at_waypoints

    slowed = LIM.scaled(0.6, 0.2)  # slower accelerations than a uniform time scaling would give
    export_motion([MotionSegment("transfer", time_stop_at_waypoints(PATH, slowed), slowed)], tmp_path)
    traj = read_trajectory_file(tmp_path / "000_transfer.json")
    assert np.allclose(timed_within(traj, LIM).acceleration, slowed.acceleration)
    same, used = retime(traj, "stop_at_waypoints", LIM, 1.0, 1.0)
    assert np.allclose(used.acceleration, slowed.acceleration) and "header records" in same.note
    assert same.duration == pytest.approx(traj.duration, abs=0.004)
    assert np.abs(same.ddq).max() <= np.abs(slowed.acceleration).max() + 1e-9
    half, _ = retime(traj, "stop_at_waypoints", LIM, 0.5)
    assert half.duration == pytest.approx(2 * traj.duration, abs=0.01)
    faster = LIM.scaled(1.0)  # a header at the robot's own limits is not a recording of a slowdown
    export_motion([MotionSegment("transit", time_stop_at_waypoints(PATH, faster), faster)], tmp_path / "b")
    assert timed_within(read_trajectory_file(tmp_path / "b" / "000_transit.json"), LIM) is LIM


def test_slow_motion_is_the_same_curve_within_the_scaled_limits():
    """A curve timed at the full limits (stop timing) replayed at S: within the limits x S (x S^2,
    x S^3) at the first of SLOW_MOTION_MARGINS that keeps them, the same curve, ends at rest."""
    from tamp.motion.retime import SLOW_MOTION_MARGINS, slow_motion
    from tamp.motion.timing import time_stop_at_waypoints

    traj = time_stop_at_waypoints(PATH, LIM)
    for speed in (0.5, 0.3, 1.0):
        kept = None
        for margin in SLOW_MOTION_MARGINS:
            q, dq, ddq = slow_motion(traj.q, traj.dq, traj.ddq, speed * margin)
            if first_violation(q, dq, ddq, LIM.scaled(speed), traj.dt) is None:
                kept = margin
                break
        assert kept is not None
        assert len(q) - 1 == int(np.ceil((traj.samples - 1) / (speed * kept) - 1e-9))
        assert np.array_equal(q[[0, -1]], traj.q[[0, -1]]) and not dq[[0, -1]].any()
        assert path_deviation(q, traj.q) < 1e-6


def test_a_curve_through_its_waypoints_that_no_blend_reproduces_replays_slower_as_it_is(tmp_path):
    """A motion that passes its interior waypoint but is no blend of straight segments (a joined
    motion through a short line's waypoint, tamp.motion.line_join): re-solving a blend through the
    waypoint leaves it, so it is replayed as it is, slower (with accelerations x S^2), and with
    another acceleration scale it falls back to the segments."""
    from tamp.motion.line_timing import along_curve, fit_line
    from tamp.motion.timing import unit_profile
    from tamp.motion.trajectory import BLENDED, TimedTrajectory

    u = np.linspace(0.0, 1.0, 21)[:, None]
    arc = PATH[0] + np.outer(np.sin(np.pi * u[:, 0] / 2), PATH[2] - PATH[0]) + 0.3 * u * (1 - u)  # a bent curve
    coef = fit_line(arc)
    q, dq, ddq = along_curve(coef, np.vstack([[0.0, 0.0, 0.0], unit_profile(1.0, 4.0, 40.0)]), arc)
    mid = q[len(q) // 2]
    curve = TimedTrajectory(q, dq, ddq, 0.001, BLENDED, "", np.stack([q[0], mid, q[-1]]), BLENDED)
    export_motion([MotionSegment("approach", curve, LIM)], tmp_path, formats=("json",))
    traj = read_trajectory_file(tmp_path / "000_approach.json")
    out, slow = retime(traj, "blended", LIM, 0.5)
    assert out.timing == "blended" and not out.note
    assert path_deviation(out.q, curve.q) < 1e-5  # the same curve
    assert 2 * curve.duration - 0.002 <= out.duration <= 2 * curve.duration / 0.9 + 0.002
    assert first_violation(out.q, out.dq, out.ddq, slow, out.dt) is None
    out, other = retime(traj, "blended", LIM, 0.5, 1.0)  # not a uniform slow-down: the segments
    assert out.timing == "stop_at_waypoints" and "leaves the simulated one" in out.note
