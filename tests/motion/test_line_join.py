"""A joint motion joined with the Cartesian lines before and after it: one motion, faster than the
three timed apart, inside the limits, on each line, through the joint motion's ends without
stopping there, and none (with the reason) when a check refuses it."""

import numpy as np
import pytest

from robots.config import arm_limits
from tamp.motion.cartesian import cartesian_path, line_check
from tamp.motion.limit_check import first_violation
from tamp.motion.line_join import LinePart, time_joined
from tamp.motion.line_timing import time_along_line
from tamp.motion.pipeline import join_lines, plan_timed_cartesian_motion, plan_timed_joint_motion
from tamp.motion.timing import time_blended
from tamp.motion.trajectory import BLENDED

LIM = arm_limits()
BOUNDS = (LIM.position_min, LIM.position_max)
TURN = np.array([0.7, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # joint 1: from one side of the robot to the other


def _line(panda_box, q_start, dz):
    """A vertical line of ``dz`` from the tool at ``q_start``: (path, on_line)."""
    pose = panda_box.fk(q_start)
    target = pose.copy()
    target[2, 3] += dz
    path = cartesian_path(q_start, target, panda_box.fk, panda_box.ik, panda_box.checker(), BOUNDS)
    return path, line_check(pose, target, panda_box.fk)


def _lift_move_lower(panda_box):
    """A lift of 10 cm from the ready pose turned one way, a joint motion, a lowering of 10 cm to the
    ready pose turned the other way: (head, joint waypoints, tail) with the parts' own timings."""
    check = panda_box.checker()
    lift, lift_on = _line(panda_box, panda_box.ready - TURN, 0.10)
    above = panda_box.ready + TURN
    down_start = panda_box.ik(panda_box.fk(above) + _up(0.10), above)
    lower, lower_on = _line(panda_box, down_start, -0.10)
    joint = np.array([lift.waypoints[-1], down_start])
    parts = (time_along_line(lift.dense, lift.waypoints, LIM, lift_on, check),
             time_blended(joint, LIM, check),
             time_along_line(lower.dense, lower.waypoints, LIM, lower_on, check))
    head = LinePart(lift.dense, lift.waypoints, lift_on, check)
    tail = LinePart(lower.dense, lower.waypoints, lower_on, check)
    return head, joint, tail, parts


def _up(dz):
    out = np.zeros((4, 4))
    out[2, 3] = dz
    return out


@pytest.mark.parametrize("with_head", [True, False])
def test_the_joined_motion_runs_through_without_stopping_and_stays_on_its_lines(panda_box, with_head):
    head, joint, tail, parts = _lift_move_lower(panda_box)
    head = head if with_head else None
    timed = parts if with_head else parts[1:]
    apart = sum(p.duration for p in timed)
    check = panda_box.checker()
    traj, why = time_joined(head, joint, check, tail, LIM, apart)
    assert traj is not None, why
    assert traj.timing == BLENDED and traj.duration < apart - 0.05  # at least 50 ms saved
    assert first_violation(traj.q, traj.dq, traj.ddq, LIM, traj.dt) is None
    start = head.dense[0] if with_head else joint[0]
    assert np.allclose(traj.q[0], start, atol=1e-12) and np.allclose(traj.q[-1], tail.dense[-1], atol=1e-12)
    assert np.abs(traj.dq[[0, -1]]).max() == 0.0  # at rest at both ends
    for q_join in joint if with_head else joint[1:]:  # it passes the joint motion's ends moving
        k = int(np.argmin(np.linalg.norm(traj.q - q_join, axis=1)))
        assert np.linalg.norm(traj.q[k] - q_join) < 1e-9 and np.linalg.norm(traj.dq[k]) > 0.1
    k_in = int(np.argmin(np.linalg.norm(traj.q - joint[-1], axis=1)))
    assert all(tail.on_line(q) for q in traj.q[k_in:])  # every sample of the lowering on its line
    heights = np.array([panda_box.fk(q)[2, 3] for q in traj.q[k_in:]])
    assert np.all(np.diff(heights) <= 1e-9)  # down the line without running back
    if with_head:
        k_out = int(np.argmin(np.linalg.norm(traj.q - joint[0], axis=1)))
        assert all(head.on_line(q) for q in traj.q[:k_out + 1])
        heights = np.array([panda_box.fk(q)[2, 3] for q in traj.q[:k_out + 1]])
        assert np.all(np.diff(heights) >= -1e-9)  # up the line
    assert np.allclose(traj.waypoints[0], start) and np.allclose(traj.waypoints[-1], tail.dense[-1])


def test_a_refused_join_gives_none_and_the_reason(panda_box):
    head, joint, tail, parts = _lift_move_lower(panda_box)
    apart = sum(p.duration for p in parts)
    calls = {"n": 0}

    def blocked(q):  # the joint motion was checked free as planned; refuse its re-check
        calls["n"] += 1
        return calls["n"] < 3

    traj, why = time_joined(head, joint, blocked, tail, LIM, apart)
    assert traj is None and "collides between the lines" in why
    strict = LinePart(tail.dense, tail.waypoints, line_check(panda_box.fk(tail.dense[0]), panda_box.fk(tail.dense[-1]),
                                                             panda_box.fk, tolerance=1e-9), tail.is_valid)
    traj, why = time_joined(head, joint, panda_box.checker(), strict, LIM, apart)
    assert traj is None and "leaves a line" in why
    traj, why = time_joined(head, joint, panda_box.checker(), tail, LIM, 0.1)  # nothing is that fast
    assert traj is None and "not faster" in why
    traj, why = time_joined(head, joint[::-1], panda_box.checker(), tail, LIM, apart)
    assert traj is None and "do not meet" in why


def test_join_lines_joins_planned_motions_and_puts_the_checker_back(panda_box):
    check = panda_box.checker()
    above = panda_box.ready + TURN
    q0 = panda_box.ready - TURN
    down_start = panda_box.ik(panda_box.fk(above) + _up(0.10), above)
    transfer = plan_timed_joint_motion(q0, down_start, check, LIM, "transfer")
    target = panda_box.fk(down_start) + _up(-0.10)
    lower = plan_timed_cartesian_motion(down_start, target, panda_box.fk, panda_box.ik, check, LIM, "place")
    on = line_check(panda_box.fk(down_start), target, panda_box.fk)
    check.set_state(panda_box.ready)
    joined = join_lines(None, None, None, transfer, check, lower, on, check, LIM, "place")
    assert joined is not None and joined.kind == "place"
    assert joined.trajectory.duration < transfer.trajectory.duration + lower.trajectory.duration
    assert np.allclose(check.current_state(), panda_box.ready)  # the checker's robot is where it was
    assert joined.plan_s == pytest.approx(transfer.plan_s + lower.plan_s)


@pytest.mark.parametrize("speed", [0.5, 0.25])
def test_an_exported_joined_motion_replays_slower_as_the_same_curve(panda_box, tmp_path, speed):
    from tamp.motion.export import MotionSegment, export_motion
    from tamp.motion.retime import PATH_TOLERANCE, path_deviation, retime
    from tamp.motion.trajectory_file import read_trajectory_file

    head, joint, tail, parts = _lift_move_lower(panda_box)
    traj, why = time_joined(head, joint, panda_box.checker(), tail, LIM, sum(p.duration for p in parts))
    assert traj is not None, why
    export_motion([MotionSegment("approach", traj, LIM)], tmp_path)
    out, slow = retime(read_trajectory_file(tmp_path / "000_approach.json"), "blended", LIM, speed)
    assert out.timing == BLENDED and "stops" not in out.note
    assert path_deviation(out.q, traj.q) < PATH_TOLERANCE
    assert traj.duration / speed - 0.01 <= out.duration <= traj.duration / speed / 0.9 + 0.01
    assert first_violation(out.q, out.dq, out.ddq, slow, out.dt) is None
