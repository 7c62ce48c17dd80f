"""Carry limits: the friction-derived acceleration bound and base timing that keeps a held stack within it."""

import numpy as np
import pytest

from robots.config import base_limits
from tamp.motion.carry_limits import (
    CARRY_SAFETY,
    TRACKING_LIMIT,
    CarryLimit,
    G,
    carry_timing,
    friction_acceleration_limit,
    held_point_acceleration,
    scaled_base_limits,
    stack_acceleration_limit,
)
from tamp.motion.limit_check import first_violation
from tamp.motion.timing import time_blended, time_stop_at_waypoints
from tamp.motion.trajectory import TimedTrajectory

# a transport-like path: drive out, turn toward the cabinet while driving, drive on
PATH = np.array([[0.0, -0.75, 1.57], [0.9, -1.2, 1.0], [1.6, 0.5, 1.57], [1.6, 3.0, 1.57]])
OFFSET = (0.8, 0.0)  # the held object in front of the base, as after a lift


def test_friction_limit_is_the_product_of_frictions_times_g_times_the_safety():
    assert friction_acceleration_limit(0.5, 0.5, safety=1.0) == pytest.approx(0.25 * G)
    assert friction_acceleration_limit(0.5, 0.9, safety=0.5) == pytest.approx(0.5 * 0.45 * G)
    with pytest.raises(ValueError):
        friction_acceleration_limit(0.0, 0.5)
    with pytest.raises(ValueError):
        friction_acceleration_limit(0.5, 0.5, safety=1.5)


def test_stack_limit_is_its_weakest_contact_within_the_tracking_cap():
    assert stack_acceleration_limit([0.9, 0.5, 0.3], safety=1.0) == pytest.approx(0.15 * G)
    assert stack_acceleration_limit([0.5, 0.5], safety=1.0, cap=10.0) == pytest.approx(0.25 * G)
    assert stack_acceleration_limit([0.3, 0.3]) == pytest.approx(CARRY_SAFETY * 0.09 * G)  # 0.66 m/s^2
    assert stack_acceleration_limit([0.5, 0.5]) == TRACKING_LIMIT  # 0.75 x 2.45 m/s^2 is above the cap
    assert stack_acceleration_limit([0.9, 0.9]) == TRACKING_LIMIT  # high friction: the arm's tracking binds
    with pytest.raises(ValueError):
        stack_acceleration_limit([0.5])


def test_held_point_acceleration_of_a_turn_in_place_is_centripetal_plus_tangential():
    n = 50
    yaw = np.linspace(0.0, 0.049, n)  # 1 rad/s, no angular acceleration
    q = np.column_stack([np.zeros(n), np.zeros(n), yaw])
    dq = np.column_stack([np.zeros(n), np.zeros(n), np.ones(n)])
    ddq = np.zeros((n, 3))
    tr = TimedTrajectory(q, dq, ddq)
    np.testing.assert_allclose(held_point_acceleration(tr, (0.8, 0.0)), 0.8)  # w^2 r
    ddq[:, 2] = 2.0
    tr = TimedTrajectory(q, dq, ddq)
    np.testing.assert_allclose(held_point_acceleration(tr, (0.8, 0.0)), np.hypot(0.8, 1.6))  # + alpha r
    ddq[:, 2], ddq[:, 0] = 0.0, 1.0  # drive ahead along x at yaw ~0 with the point ahead: adds up
    tr = TimedTrajectory(q, np.zeros((n, 3)), ddq)
    np.testing.assert_allclose(held_point_acceleration(tr, (0.8, 0.0)), 1.0)


def test_scaled_base_limits_set_linear_acceleration_and_keep_the_ramp_time():
    lim = base_limits()
    fast = scaled_base_limits(lim, 3.0)
    assert fast.acceleration[:2].tolist() == [3.0, 3.0] and fast.acceleration[2] == lim.acceleration[2]
    np.testing.assert_allclose(fast.acceleration[:2] / fast.jerk[:2], lim.acceleration[:2] / lim.jerk[:2])
    np.testing.assert_array_equal(fast.velocity, lim.velocity)


def test_carry_timing_keeps_the_held_point_within_the_limit_where_a_plain_blend_does_not():
    lim = base_limits()
    carry = CarryLimit(OFFSET, 1.2)
    plain = time_blended(PATH, lim)
    assert held_point_acceleration(plain, OFFSET).max() > 1.5  # the unbounded blend is too harsh
    tr, _ = carry_timing(PATH, lim, carry)
    peak = held_point_acceleration(tr, OFFSET).max()
    assert peak <= carry.max_acceleration * 1.001
    assert first_violation(tr.q, tr.dq, tr.ddq, lim, tr.dt) is None
    np.testing.assert_allclose(tr.q[0], PATH[0]) and np.testing.assert_allclose(tr.q[-1], PATH[-1], atol=1e-9)
    assert np.abs(tr.dq[[0, -1]]).max() < 1e-9 and np.abs(tr.ddq[[0, -1]]).max() < 1e-9
    assert "carry: held point peak" in tr.note
    assert plain.duration < tr.duration


def test_carry_timing_at_the_derived_limit_beats_stopping_at_waypoints():
    lim = base_limits()
    carry = CarryLimit(OFFSET, stack_acceleration_limit([0.5, 0.5, 0.5]))
    tr, _ = carry_timing(PATH, lim, carry)
    stop = time_stop_at_waypoints(PATH, lim)
    assert held_point_acceleration(tr, OFFSET).max() <= carry.max_acceleration * 1.001
    assert tr.duration < 0.97 * stop.duration


def test_a_generous_limit_leaves_the_blend_as_it_is():
    lim = base_limits()
    tr, _ = carry_timing(PATH, lim, CarryLimit(OFFSET, 50.0))
    plain = time_blended(PATH, lim)
    assert tr.samples == plain.samples
    np.testing.assert_array_equal(tr.q, plain.q)


def test_carry_timing_rechecks_only_the_chosen_blends_and_never_returns_one_that_collides():
    """The speed-scale search runs on the limits alone: with a free world, one re-check pass of the
    chosen blend (re-checking every trial blend was 11 passes here). With an obstacle inside the
    corners the blends cut (off the waypoints' straight segments), the timing returned is
    collision-free at every sample and says that the blend collided."""
    from tamp.motion.timing import first_invalid_sample, time_stop_at_waypoints

    lim = base_limits()
    carry = CarryLimit(OFFSET, 1.2)
    stop = time_stop_at_waypoints(PATH, lim)
    calls = []

    def counted(q):
        calls.append(1)
        return True

    first_invalid_sample(stop.q, counted, 0.01)
    one_pass = len(calls)  # the checks of one trajectory at this resolution (about its length / 0.01)
    calls.clear()
    fast, _ = carry_timing(PATH, lim, carry, is_valid=counted, resolution=0.01)
    assert len(calls) <= 1.5 * one_pass

    cut = np.abs(fast.q[:, :2][:, None, :] - stop.q[None, :, :2]).sum(axis=2).min(axis=1)
    k = int(np.argmax(cut))  # where the chosen blend strays farthest from the waypoints' segments
    assert cut[k] > 0.01
    centre = fast.q[k, :2]

    def free(q):
        return bool(np.linalg.norm(q[:2] - centre) > 0.5 * cut[k])

    tr, _ = carry_timing(PATH, lim, carry, is_valid=free, resolution=0.01)
    assert "blend collides" in tr.note
    assert all(free(q) for q in tr.q)
    assert held_point_acceleration(tr, OFFSET).max() <= carry.max_acceleration * 1.001


# --- arm motions with riders: the held object's friction demand ------------------------------
def _held_poses(tilt_gain: float = 0.0):
    """A held object 0.8 m out along joint 1's lever (turning joint 1 swings it, joint 3 lowers
    it), tilted by ``tilt_gain`` x joint 2, with a rider 0.1 m further out."""
    from robots.kinematics import rot_z

    def poses(q):
        out = np.eye(4)
        out[:3, :3] = rot_z(q[0])[:3, :3]
        c, s = np.cos(tilt_gain * q[1]), np.sin(tilt_gain * q[1])
        out[:3, :3] = out[:3, :3] @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        out[:3, 3] = (0.8 * np.cos(q[0]), 0.8 * np.sin(q[0]), 0.5 + 0.1 * q[2])
        rider = out.copy()
        rider[:3, 3] = (0.9 * np.cos(q[0]), 0.9 * np.sin(q[0]), 0.5 + 0.1 * q[2])
        return [out, rider]
    return poses


def _analytic_demand(traj) -> float:
    """The rider's (r = 0.9 m) demand from the trajectory's own joint velocities and accelerations."""
    a_h = 0.9 * np.hypot(traj.ddq[:, 0], traj.dq[:, 0] ** 2)
    return float((a_h / np.maximum(0.05, 1.0 + 0.1 * traj.ddq[:, 2] / G)).max())


def test_arm_carry_timing_keeps_the_riders_demand_within_the_limit_and_is_slower_than_full_speed():
    from robots.config import arm_limits
    from tamp.motion.carry_limits import arm_carry_timing, held_object_demand

    lim = arm_limits()
    path = np.zeros((3, 7))
    path[1, 0], path[2, 0], path[2, 2] = 0.3, 0.5, -0.5  # swing, then swing and lower
    carry = CarryLimit((0.8, 0.0), 1.8)
    fast = time_stop_at_waypoints(path, lim)
    peak_fast, _ = held_object_demand(fast, _held_poses())
    assert peak_fast > carry.max_acceleration  # full speed flings them
    assert peak_fast == pytest.approx(_analytic_demand(fast), rel=0.03)  # the finite differences are right
    slow, _ = arm_carry_timing(path, lim, carry, _held_poses())
    peak, static = held_object_demand(slow, _held_poses())
    assert peak <= carry.max_acceleration and static == pytest.approx(0.0, abs=1e-9)
    assert _analytic_demand(slow) <= carry.max_acceleration * 1.02
    assert slow.duration > fast.duration
    assert np.allclose(slow.q[-1], path[-1]) and "riders' demand" in slow.note


def test_arm_carry_timing_refuses_a_path_that_tilts_the_held_object():
    from robots.config import arm_limits
    from tamp.motion.carry_limits import RiderSlipError, arm_carry_timing

    path = np.zeros((2, 7))
    path[1, 1] = 0.3  # tilts the held object by 0.3 rad: g sin(0.3) = 2.9 m/s^2 at rest
    with pytest.raises(RiderSlipError, match="tilts"):
        arm_carry_timing(path, arm_limits(), CarryLimit((0.8, 0.0), 1.8), _held_poses(tilt_gain=1.0))


def test_a_blend_ruckig_refuses_falls_back_to_slowed_stops_within_the_carry_limit(monkeypatch):
    """A RuckigError in the carry's blend (a rounding corner case of its inputs) costs time, not
    the run and not the riders: the stop-timed options are slowed within the carry limit too."""
    from ruckig import RuckigError

    from tamp.motion import timing

    def refuse(*args, **kwargs):
        raise RuckigError("[ruckig] target velocity -1.000000 of DoF 0 undercuts its minimum velocity limit")

    monkeypatch.setattr(timing, "time_blended", refuse)
    carry = CarryLimit(OFFSET, 1.2)
    tr, used = carry_timing(PATH, base_limits(), carry)
    assert tr.timing == "stop_at_waypoints" and "blend refused by ruckig" in tr.note
    assert held_point_acceleration(tr, OFFSET).max() <= carry.max_acceleration * 1.001
    assert first_violation(tr.q, tr.dq, tr.ddq, used, tr.dt) is None
