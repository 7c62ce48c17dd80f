"""The limit check names the first violation precisely: quantity, joint, sample, value vs limit."""

import numpy as np

from robots.config import arm_limits
from tamp.motion.limit_check import finite_differences, first_violation
from tamp.motion.timing import time_stop_at_waypoints

LIM = arm_limits()
MID = (LIM.position_min + LIM.position_max) / 2


def good():
    return time_stop_at_waypoints(np.array([MID, MID + [0.5, -0.3, 0.2, 0.4, 0.1, 0.6, -0.2]]), LIM)


def test_good_trajectory_passes():
    t = good()
    assert first_violation(t.q, t.dq, t.ddq, LIM, t.dt) is None


def test_position_out_of_bounds_is_named():
    t = good()
    q = t.q.copy()
    q[40, 3] = 0.1  # joint 4 must stay below -0.0698
    v = first_violation(q, t.dq, t.ddq, LIM, t.dt)
    assert (v.quantity, v.joint, v.sample) == ("position", 3, 40)
    assert v.limit == LIM.position_max[3]
    assert "q4" in v.message(t.dt) and "sample 40" in v.message(t.dt)


def test_a_one_sample_bump_breaks_jerk_at_that_sample():
    t = good()
    q = t.q.copy()
    q[200, 1] += 2e-6  # 2 urad: invisible in position and acceleration, too much jerk
    v = first_violation(q, None, None, LIM, t.dt)
    assert v.quantity.startswith("jerk") and v.joint == 1 and v.joint_name == "panda_joint2"
    # the third difference ending at 201 holds -3x the bump: that one breaks the limit
    assert v.sample == 201 and abs(v.value) > LIM.jerk[1] and v.limit == LIM.jerk[1]


def test_the_earliest_sample_wins_over_the_quantity_order():
    t = good()
    q = t.q.copy()
    q[300, 2] += 1e-5  # breaks acceleration and jerk at 300
    q[100, 4] += 3e-6  # breaks only jerk (9000 > 7500), earlier
    v = first_violation(q, None, None, LIM, t.dt)
    assert (v.joint, v.sample) == (4, 101) and v.quantity.startswith("jerk")


def test_not_starting_at_rest_is_named():
    t = good()
    dq = t.dq.copy()
    dq[0, 5] = 0.01
    v = first_violation(t.q, dq, t.ddq, LIM, t.dt)
    assert v.quantity == "not at rest (velocity)" and v.joint == 5 and v.sample == 0


def test_a_jump_at_the_end_breaks_velocity():
    t = good()
    q = t.q.copy()
    q[-1, 0] += 0.01  # a 10 mrad jump in the last millisecond = 10 rad/s
    v = first_violation(q, None, None, LIM, t.dt)
    assert v.joint == 0 and v.sample >= len(q) - 2 and v.quantity.startswith("velocity")


def test_finite_differences_assume_rest_outside_the_samples():
    q = np.zeros((5, 7))
    v, a, j = finite_differences(q, 0.001)
    assert v.shape == (10, 7) and not v.any() and not a.any() and not j.any()


def test_listed_velocities_must_match_the_positions():
    t = good()
    dq = t.dq.copy()
    dq[150:, 6] = 0.0  # the velocity column zeroed from sample 150 on, positions still moving
    v = first_violation(t.q, dq, t.ddq, LIM, t.dt)
    assert v is not None and v.quantity.startswith("listed velocity vs positions") and v.joint == 6


def test_a_single_sample_is_a_valid_hold_and_bad_shapes_are_errors():
    import pytest

    assert first_violation(MID[None, :], np.zeros((1, 7)), np.zeros((1, 7)), LIM, 0.001) is None
    with pytest.raises(ValueError, match="shape"):
        first_violation(np.zeros((5, 6)), None, None, LIM, 0.001)
