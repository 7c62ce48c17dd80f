"""The wrist-distance condition never refuses a pose the arm reaches, is tight, and spares the IK's descents."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots.ik as ik
from robots.config import load_robot_config
from robots.ik import IKFailure, solve_ik
from robots.kinematics import arm_base_transform, joint_frames, rot_x, rot_z, transform
from robots.wrist_reach import (
    _TCP_IN_LINK7,
    _WRIST_IN_LINK7,
    cos_span,
    elbow_span,
    wrist_miss,
    wrist_span,
)

LIMITS = load_robot_config().arm


@settings(max_examples=200, deadline=None)
@given(st.floats(-10.0, 10.0), st.floats(-4.0, 4.0), st.floats(0.0, 8.0))
def test_cos_span_is_the_min_and_max_over_the_interval(phase, low, width):
    q = np.linspace(low, low + width, 20001)
    lo, hi = cos_span(phase, low, low + width)
    assert lo == pytest.approx(np.cos(q + phase).min(), abs=1e-6)
    assert hi == pytest.approx(np.cos(q + phase).max(), abs=1e-6)


def _shoulder_to_wrist(q):
    frames = joint_frames(q)
    return float(np.linalg.norm(frames[4][:3, 3] - frames[1][:3, 3]))


def test_elbow_span_is_the_shoulder_to_wrist_range_of_joint_4():
    near, far = elbow_span(LIMITS)
    q = np.zeros(7)
    dists = []
    for q4 in np.linspace(LIMITS.position_min[3], LIMITS.position_max[3], 3001):
        q[3] = q4
        dists.append(_shoulder_to_wrist(q))
    assert near == pytest.approx(min(dists), abs=1e-6)
    assert far == pytest.approx(max(dists), abs=1e-6)
    rng = np.random.default_rng(4)
    for _ in range(200):  # the other joints do not change it
        q = rng.uniform(LIMITS.position_min, LIMITS.position_max)
        assert near - 1e-9 <= _shoulder_to_wrist(q) <= far + 1e-9


def test_wrist_span_holds_every_reached_pose_and_is_tight():
    rng = np.random.default_rng(9)
    q7s = np.linspace(LIMITS.position_min[6], LIMITS.position_max[6], 4001)
    for _ in range(300):
        q = rng.uniform(LIMITS.position_min, LIMITS.position_max)
        tcp = joint_frames(q)[7]
        near, far = wrist_span(tcp, LIMITS)
        assert near - 1e-9 <= _shoulder_to_wrist(q) <= far + 1e-9
        link7 = tcp @ np.linalg.inv(_TCP_IN_LINK7)
        wrist = joint_frames(q)[4][:3, 3]  # the circle's point at q's own q7 is the FK's wrist
        np.testing.assert_allclose(link7[:3, 3] + link7[:3, :3] @ rot_z(-q[6]) @ _WRIST_IN_LINK7, wrist, atol=1e-9)
        circle = link7[:3, 3] + (link7[:3, :3] @ np.stack([rot_z(-a) @ _WRIST_IN_LINK7 for a in q7s]).T).T
        shoulder = joint_frames(q)[1][:3, 3]
        dists = np.linalg.norm(circle - shoulder, axis=1)
        assert near == pytest.approx(dists.min(), abs=1e-5)
        assert far == pytest.approx(dists.max(), abs=1e-5)


def _pointing_away(distance):
    """A TCP pose (panda_link0 frame) ``distance`` m straight out from the shoulder, the hand's
    approach axis pointing away from it: inside the TCP's reach sphere for distance < 1.067 m."""
    approach = np.array([1.0, 0.0, 0.0])
    rot = np.column_stack([np.array([0.0, 0.0, 1.0]), np.cross(approach, [0.0, 0.0, 1.0]), approach])
    return transform(rot, (distance, 0.0, 0.333))


def test_ik_refuses_a_wrist_the_elbow_cannot_reach_before_any_descent(monkeypatch):
    local = _pointing_away(0.95)
    target = arm_base_transform((0, 0, 0)) @ local
    near, _ = wrist_span(local, LIMITS)
    assert near > elbow_span(LIMITS)[1] + 0.01  # the precondition: the wrist is past the elbow's reach
    calls = []
    real_chain = ik.chain
    monkeypatch.setattr(ik, "chain", lambda q: calls.append(1) or real_chain(q))
    with pytest.raises(IKFailure, match="puts the wrist") as exc:
        solve_ik(target, (0, 0, 0), LIMITS, attempts=30)
    assert exc.value.reason == "out_of_reach" and not calls
    # without the condition the descents find nothing either, after spending their restarts
    monkeypatch.setattr(ik, "wrist_miss", lambda *args: None)
    with pytest.raises(IKFailure) as exc:
        solve_ik(target, (0, 0, 0), LIMITS, attempts=30)
    assert exc.value.reason == "no_convergence" and len(calls) > 30 * ik.STALL_WINDOW


def test_ik_still_reaches_a_pose_just_inside_the_wrist_span():
    local = _pointing_away(0.92)
    _, far = elbow_span(LIMITS)
    near, _ = wrist_span(local, LIMITS)
    assert far - 0.01 < near < far  # reachable with the wrist nearly stretched out
    target = arm_base_transform((0, 0, 0)) @ local
    sol = solve_ik(target, (0, 0, 0), LIMITS, attempts=30)
    reached = arm_base_transform((0, 0, 0)) @ joint_frames(sol.q)[7]
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-3


def test_a_pose_within_the_ik_tolerances_of_a_reached_one_is_never_refused():
    """The slack: a target off a reached TCP pose by the IK's position and orientation tolerances
    (which a converged descent accepts) is not refused, also with the elbow and joint 7 at their limits."""
    rng = np.random.default_rng(21)
    pos_tol, rot_tol = 5e-4, 5e-3
    for k in range(400):
        q = rng.uniform(LIMITS.position_min, LIMITS.position_max)
        if k % 2:
            q[3] = LIMITS.position_min[3] if k % 4 == 1 else LIMITS.position_max[3]
        if k % 3 == 0:
            q[6] = LIMITS.position_min[6] if k % 6 == 0 else LIMITS.position_max[6]
        tcp = joint_frames(q)[7]
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        turn = rot_z(np.arctan2(axis[1], axis[0])) @ rot_x(rot_tol) @ rot_z(-np.arctan2(axis[1], axis[0]))
        off = tcp.copy()
        off[:3, :3] = turn @ tcp[:3, :3]
        off[:3, 3] += pos_tol * rng.normal(size=3) / np.sqrt(3.0)
        assert wrist_miss(off, LIMITS, pos_tol, rot_tol) is None
