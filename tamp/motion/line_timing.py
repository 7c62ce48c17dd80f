"""Timing a straight-line tool motion along its dense IK points without stopping on the way.

A Cartesian line (tamp.motion.cartesian) is reduced to the few joint waypoints whose straight
joint segments keep the tool within its tolerance of the line, and stop-at-waypoint timing stops
at each of them: a 10 cm approach with three waypoints stops once in the middle. Here the line's
dense IK points (one every centimetre, each on the line) are fitted with one smooth joint curve,
a polynomial in the share of the arc length with the ends exact (:func:`fit_line`), and one
rest-to-rest ruckig profile of that share is run along it, at limits that keep every joint within
its velocity limit and :data:`SHARES` of its acceleration and jerk ones. Kept only when every
sample is inside the joint limits, the tool stays within the line's tolerances (every
:data:`CHECK_EVERY`-th sample and the last, by forward kinematics), ``is_valid`` holds on samples
``resolution`` apart, and it is faster than stopping. The dense points' segments were checked
when the line was planned (every ``resolution``), so ``is_valid`` is asked again only when a
sample strays more than :data:`NEAR_CHECKED` of ``resolution`` from them (an interval the
planner's own checks already leave between checked states is ten times that); otherwise the stop timing of the reduced
waypoints, with the reason in its note. The waypoints it keeps are the reduced ones either way
(what ``tamp export`` re-times).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from robots.limits import JointLimits
from tamp.motion.limit_check import first_violation
from tamp.motion.retime import path_deviation
from tamp.motion.timing import (
    IsValid,
    as_path,
    first_invalid_sample,
    time_stop_at_waypoints,
    unit_profile,
)
from tamp.motion.trajectory import BLENDED, DT, STOP_AT_WAYPOINTS, TimedTrajectory

DEGREE = 5  # of the polynomial in arc length fitted through the dense points (ends exact)
SHARES = (1.0, 0.8, 0.6)  # of the acceleration and jerk limits the arc-length profile tries, in turn
# (below 1, the rest is kept for the curve's bends; at 1 the limit check alone decides: on two
# 15-object runs, starting at 0.8 made the runs 0.2 s and 1.3 s slower)
CHECK_EVERY = 10  # samples between the tool-pose checks against the line (10 ms: ~4 mm of travel on a fast line)
NEAR_CHECKED = 0.05  # of ``resolution``: samples this close to the dense points' checked segments need no new check


def fit_line(pts: np.ndarray, degree: int = DEGREE) -> np.ndarray:
    """Coefficients (rows: powers 0..k, columns: joints) of q(u), u in [0, 1] the share of the
    joint-space arc length: q(0) and q(1) are the ends exactly, the rest a least-squares fit of
    the interior points (the IK points of a straight line lie on a smooth curve, up to the IK's
    tolerance)."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    u = arc / arc[-1]
    a, b = pts[0], pts[-1]
    k = max(0, min(degree - 2, len(pts) - 3))  # the bubble u (1 - u) P(u), P of degree k
    coef = np.zeros((degree + 1, pts.shape[1]))
    coef[0], coef[1] = a, b - a
    inner = u[1:-1]
    if len(inner):
        bubble = inner * (1.0 - inner)
        basis = np.stack([bubble * inner**i for i in range(k + 1)], axis=1)
        resid = pts[1:-1] - (a + np.outer(inner, b - a))
        p, *_ = np.linalg.lstsq(basis, resid, rcond=None)
        for i in range(k + 1):  # u (1 - u) u^i = u^(i+1) - u^(i+2)
            coef[i + 1] += p[i]
            coef[i + 2] -= p[i]
    return coef


def poly(coef: np.ndarray, u: np.ndarray, order: int) -> np.ndarray:
    """The ``order``-th derivative of the polynomial ``coef`` at ``u`` (rows: u, columns: joints)."""
    c = coef
    for _ in range(order):
        c = c[1:] * np.arange(1, len(c))[:, None]
    return np.stack([u**i for i in range(len(c))], axis=1) @ c if len(c) else np.zeros((len(u), coef.shape[1]))


def _profile(coef: np.ndarray, limits: JointLimits, share: float, dt: float) -> np.ndarray:
    """Rest-to-rest samples [u, du, ddu] of u from 0 to 1 within :func:`u_limits`."""
    return np.vstack([[0.0, 0.0, 0.0], unit_profile(*u_limits(coef, limits, share), dt)])


def u_limits(coef: np.ndarray, limits: JointLimits, share: float) -> tuple[float, float, float]:
    """Velocity, acceleration and jerk limits of u along the curve ``coef`` that keep every joint
    inside its velocity limit and ``share`` of its acceleration and jerk ones (derivatives bounded
    on a grid)."""
    grid = np.linspace(0.0, 1.0, 101)
    d1 = np.abs(poly(coef, grid, 1)).max(axis=0)
    d2 = np.abs(poly(coef, grid, 2)).max(axis=0)
    moving = d1 > 1e-12
    vel = float(np.min(limits.velocity[moving] / d1[moving]))
    acc = float(np.min(share * limits.acceleration[moving] / d1[moving]))
    # the path's curvature takes q'' u'^2 of the acceleration: slow down until it fits in the rest
    curved = d2 > 1e-12
    if curved.any() and share < 1.0:
        vel = min(vel, float(np.sqrt(np.min((1.0 - share) * limits.acceleration[curved] / d2[curved]))))
    jerk = float(np.min(share * limits.jerk[moving] / d1[moving]))
    return vel, acc, jerk


def along_curve(coef: np.ndarray, prof: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, dq, ddq) of the polynomial path at the profile's samples, the ends exactly the points'."""
    u, du, ddu = prof[:, 0], prof[:, 1], prof[:, 2]
    q = poly(coef, u, 0)
    d1, d2 = poly(coef, u, 1), poly(coef, u, 2)
    dq = d1 * du[:, None]
    ddq = d2 * (du**2)[:, None] + d1 * ddu[:, None]
    q[0], q[-1] = pts[0], pts[-1]
    return q, dq, ddq


OnLine = Callable[[np.ndarray], bool]  # q -> whether the tool at q is within the line's tolerances


def first_off_line(q: np.ndarray, on_line: OnLine) -> int | None:
    """The first of every :data:`CHECK_EVERY`-th sample of ``q`` (and the last) whose tool is off
    the line, or None."""
    return next((k for k in [*range(0, len(q), CHECK_EVERY), len(q) - 1] if not on_line(q[k])), None)


def first_collision_off_the_points(q: np.ndarray, pts: np.ndarray, is_valid: IsValid,
                                   resolution: float) -> int | None:
    """The first invalid sample of ``q`` (checked ``resolution`` apart), asked only when ``q``
    strays more than :data:`NEAR_CHECKED` of ``resolution`` from the dense points' checked
    segments ``pts``; else None."""
    if path_deviation(q, pts) <= NEAR_CHECKED * resolution:
        return None
    return first_invalid_sample(q, is_valid, resolution)


def time_along_line(dense: np.ndarray, waypoints: np.ndarray, limits: JointLimits, on_line: OnLine,
                    is_valid: IsValid | None = None, resolution: float = 0.02, dt: float = DT) -> TimedTrajectory:
    """The line through its ``dense`` IK points without stops (module docstring), or the stop timing
    of its reduced ``waypoints`` with the reason in ``note``."""
    safe = time_stop_at_waypoints(waypoints, limits, dt)
    pts = as_path(dense, limits)
    if len(pts) <= 2 or len(safe.waypoints) <= 2:  # one straight segment: one rest-to-rest profile already
        return safe
    coef = fit_line(pts)
    sampled, reason = None, ""
    for share in SHARES:
        sampled = along_curve(coef, _profile(coef, limits, share, dt), pts)
        if (bad := first_violation(*sampled, limits, dt)) is None:
            break
        sampled, reason = None, f"line timing breaks a limit: {bad.message(dt)}"
    if sampled is not None:
        q, dq, ddq = sampled
        if len(q) >= safe.samples:
            reason = f"line timing is not faster ({(len(q) - 1) * dt:.3f} s vs {safe.duration:.3f} s)"
        elif (off := first_off_line(q, on_line)) is not None:
            reason = f"line timing leaves the line at t={off * dt:.3f} s"
        elif is_valid is not None and (k := first_collision_off_the_points(q, pts, is_valid, resolution)) is not None:
            reason = f"line timing collides at t={k * dt:.3f} s"
        else:
            return TimedTrajectory(q, dq, ddq, dt, BLENDED, "", safe.waypoints, BLENDED)
    return TimedTrajectory(safe.q, safe.dq, safe.ddq, dt, STOP_AT_WAYPOINTS, reason, safe.waypoints, BLENDED)
