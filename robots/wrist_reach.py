"""Where the Panda's wrist can be: a necessary condition on an IK target, checked in microseconds.

The shoulder (panda_link2's origin) and the wrist (panda_link5's, where joints 5 and 6 meet) are
joined by the upper arm and the forearm, so their distance depends on the elbow (joint 4) alone:
``d^2 = A - B cos(q4 + psi)``, bounded by joint 4's limits. A TCP pose fixes panda_link7's frame;
the wrist then lies on a circle of radius 0.088 m about link7's origin, at an angle set by joint 7
alone, inside joint 7's limits. A target whose circle lies wholly nearer to or farther from the
shoulder than the elbow allows has no IK solution with any joints: the damped least-squares
descents would spend all their restarts on it (of the 385 IK calls of a 15-object run that did
not converge, 364 were such targets; the 385 took 4.6 s of its 26 s wall, scripts/ik_outcomes.py).
Pure math on :mod:`robots.kinematics`.
"""

from __future__ import annotations

import math

import numpy as np

from robots.kinematics import joint_frames
from robots.limits import JointLimits

_ZERO = np.zeros(7)
_FRAMES = joint_frames(_ZERO)
_SHOULDER = _FRAMES[1][:3, 3]  # panda_link2's origin: joints 1 and 2 meet there, whatever q
_TCP_IN_LINK7 = np.linalg.inv(_FRAMES[6]) @ _FRAMES[7]  # rigid: joint 7 turns link7 and the hand together
_LINK7_IN_TCP = np.linalg.inv(_TCP_IN_LINK7)
_WRIST_IN_LINK7 = (np.linalg.inv(_FRAMES[6]) @ np.append(_FRAMES[4][:3, 3], 1.0))[:3]  # at q7 = 0
# TCP to wrist, the same for every q7 (0.23 m): a pose turned by a small angle moves the wrist by at most this times it
WRIST_LEVER = float(np.linalg.norm(_TCP_IN_LINK7[:3, 3] - _WRIST_IN_LINK7))
WRIST_MARGIN = 1e-3  # m of slack on top of what the IK's tolerances allow


def cos_span(phase: float, low: float, high: float) -> tuple[float, float]:
    """(min, max) of ``cos(q + phase)`` over ``low <= q <= high``: the ends and the turning points inside."""
    values = [math.cos(low + phase), math.cos(high + phase)]
    k = math.ceil((low + phase) / math.pi)
    while k * math.pi <= high + phase:
        values.append(1.0 if k % 2 == 0 else -1.0)
        k += 1
    return min(values), max(values)


def _elbow_coefficients() -> tuple[float, float, float]:
    """(A, B, psi) of ``d^2(q4) = A - B cos(q4 + psi)``, from the chain at q4 = 0, pi/2, pi."""
    def d2(q4: float) -> float:
        q = _ZERO.copy()
        q[3] = q4
        frames = joint_frames(q)
        return float(np.sum((frames[4][:3, 3] - frames[1][:3, 3]) ** 2))

    f0, f1, f2 = d2(0.0), d2(0.5 * math.pi), d2(math.pi)
    a = 0.5 * (f0 + f2)
    c, s = a - f0, f1 - a  # B cos(psi) and B sin(psi): d^2 = A - B cos(psi) cos(q4) + B sin(psi) sin(q4)
    return a, math.hypot(c, s), math.atan2(s, c)


_ELBOW = _elbow_coefficients()


def elbow_span(limits: JointLimits) -> tuple[float, float]:
    """(nearest, farthest) shoulder-to-wrist distance [m] that joint 4's limits allow."""
    a, b, psi = _ELBOW
    lo, hi = cos_span(psi, float(limits.position_min[3]), float(limits.position_max[3]))
    return math.sqrt(max(0.0, a - b * hi)), math.sqrt(max(0.0, a - b * lo))


def wrist_span(local_tcp: np.ndarray, limits: JointLimits) -> tuple[float, float]:
    """(nearest, farthest) shoulder-to-wrist distance [m] over joint 7's limits for a TCP pose
    ``local_tcp`` (4x4, panda_link0 frame)."""
    link7 = np.asarray(local_tcp, dtype=float) @ _LINK7_IN_TCP
    b = link7[:3, :3].T @ (link7[:3, 3] - _SHOULDER)  # shoulder-to-link7 in link7's axes
    v = _WRIST_IN_LINK7  # the wrist in link7's axes at q7 turns to Rz(-q7) v
    # |b + Rz(-q7) v|^2 = |b|^2 + |v|^2 + 2 b_z v_z + 2 (p cos q7 + r sin q7)
    p, r = b[0] * v[0] + b[1] * v[1], b[0] * v[1] - b[1] * v[0]
    lo, hi = cos_span(-math.atan2(r, p), float(limits.position_min[6]), float(limits.position_max[6]))
    fixed, amp = float(b @ b + v @ v + 2.0 * b[2] * v[2]), 2.0 * math.hypot(p, r)
    return math.sqrt(max(0.0, fixed + amp * lo)), math.sqrt(max(0.0, fixed + amp * hi))


def wrist_miss(local_tcp: np.ndarray, limits: JointLimits, position_tol: float,
               orientation_tol: float) -> tuple[float, float, float, float] | None:
    """(wrist near, far, elbow near, far) [m] when no pose within ``position_tol`` [m] and
    ``orientation_tol`` [rad] of ``local_tcp`` (4x4, panda_link0 frame) puts the wrist where the
    elbow allows (:func:`wrist_span` against :func:`elbow_span`), else None: such a target has no
    IK solution within those tolerances."""
    near, far = wrist_span(local_tcp, limits)
    elbow_near, elbow_far = elbow_span(limits)
    slack = WRIST_MARGIN + position_tol + WRIST_LEVER * orientation_tol
    if far < elbow_near - slack or near > elbow_far + slack:
        return near, far, elbow_near, elbow_far
    return None
