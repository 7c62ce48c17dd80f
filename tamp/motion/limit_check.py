"""Check sampled joint trajectories against the limits, the way a 1 kHz controller would see them.

Velocity, acceleration and jerk are finite differences of the positions at the sample period,
with the robot assumed at rest before the first and after the last sample; the listed velocities
and accelerations are checked too, and the first violation is named precisely.

Numeric precision: the n-th finite difference of float64 positions carries rounding of about
``2**n * POSITION_ROUNDING_ULPS * eps * max(|q|, 1) / dt**n`` (eps = 2.2e-16); a base drive at 6 m
timed exactly at its 5 m/s^3 jerk limit differences to 5.00001 (re-timed at 0.25 m/s over 37 s:
5.00006). That rounding slack is added to
each finite-difference limit, per joint, so a trajectory timed at a limit passes while a real
excess (a 10 nm bump on a cruising base is 30 m/s^3 of jerk) still fails.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.limits import JointLimits

REST_TOL_VELOCITY = 1e-6  # rad/s: listed velocity at the first/last sample
REST_TOL_ACCELERATION = 1e-5  # rad/s^2
RELATIVE_TOL = 1e-6  # limits are compared with this relative slack (float rounding only)
POSITION_ROUNDING_ULPS = 16.0  # rounding of a computed float64 position (ruckig, then p0 + s d), in eps * max(|q|, 1)


@dataclass(frozen=True)
class Violation:
    """The first sample where a trajectory breaks a limit."""

    quantity: str
    joint: int
    sample: int
    value: float
    limit: float
    joint_name: str = ""

    def message(self, dt: float) -> str:
        name = self.joint_name or f"joint {self.joint + 1}"
        return (
            f"{self.quantity}: {name} (q{self.joint + 1}) at sample {self.sample} "
            f"(t={self.sample * dt:.3f} s) is {self.value:.6g}, limit {self.limit:.6g}"
        )


def _first(mask: np.ndarray) -> tuple[int, int] | None:
    """(sample, joint) of the earliest True entry in an (N, dof) mask."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    row = int(rows[0])
    return row, int(np.flatnonzero(mask[row])[0])


def _check_abs(values: np.ndarray, limit: np.ndarray, quantity: str, names, slack: np.ndarray | float = 0.0) -> Violation | None:
    bad = ~np.isfinite(values) | (np.abs(values) > limit * (1 + RELATIVE_TOL) + 1e-12 + slack)
    hit = _first(bad)
    if hit is None:
        return None
    row, j = hit
    return Violation(quantity, j, row, float(values[row, j]), float(limit[j]), names[j])


def rounding_slack(q: np.ndarray, order: int, dt: float) -> np.ndarray:
    """Per joint, the rounding an ``order``-th finite difference of the positions ``q`` can carry."""
    eps_q = POSITION_ROUNDING_ULPS * np.finfo(float).eps * np.maximum(np.max(np.abs(q), axis=0), 1.0)
    return (2.0**order) * eps_q / dt**order


def finite_differences(q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity, acceleration, jerk by backward differences, at rest before and after the samples.

    Row k of each array is the difference ending at sample k of the padded sequence (3 rest
    samples before, 3 after), so a row index minus 3 is the trajectory sample it belongs to.
    """
    padded = np.concatenate([np.repeat(q[:1], 3, axis=0), q, np.repeat(q[-1:], 3, axis=0)])
    v = np.diff(padded, axis=0) / dt
    a = np.diff(v, axis=0) / dt
    j = np.diff(a, axis=0) / dt
    return v, a, j


def _check_consistency(q: np.ndarray, dq: np.ndarray, limits: JointLimits, dt: float) -> Violation | None:
    """Listed velocities must match the positions' central differences (within a_max * dt)."""
    central = (q[2:] - q[:-2]) / (2 * dt)
    gap = np.abs(central - dq[1:-1])
    tol = limits.acceleration * dt
    hit = _first(gap > tol)
    if hit is None:
        return None
    row, j = hit
    return Violation("listed velocity vs positions (difference)", j, row + 1, float(gap[row, j]), float(tol[j]),
                     limits.names[j])


def first_violation(
    q: np.ndarray, dq: np.ndarray | None, ddq: np.ndarray | None, limits: JointLimits, dt: float
) -> Violation | None:
    """The first limit violation of a sampled trajectory, or None when every sample is inside."""
    q = np.asarray(q, dtype=float)
    names = limits.names
    if q.ndim != 2 or q.shape[1] != limits.dof or q.shape[0] < 1:
        raise ValueError(f"trajectory must be (N >= 1, {limits.dof}) positions, got shape {q.shape}")
    bad = ~np.isfinite(q) | (q < limits.position_min - 1e-9) | (q > limits.position_max + 1e-9)
    hit = _first(bad)
    if hit is not None:
        row, j = hit
        value = float(q[row, j])
        bound = limits.position_min[j] if value < limits.position_min[j] else limits.position_max[j]
        return Violation("position", j, row, value, float(bound), names[j])
    for listed, quantity, tol in ((dq, "velocity", REST_TOL_VELOCITY), (ddq, "acceleration", REST_TOL_ACCELERATION)):
        if listed is None:
            continue
        listed = np.asarray(listed, dtype=float)
        for row in (0, listed.shape[0] - 1):
            j = int(np.argmax(np.abs(listed[row])))
            if not np.isfinite(listed[row, j]) or abs(listed[row, j]) > tol:
                return Violation(f"not at rest ({quantity})", j, row, float(listed[row, j]), tol, names[j])
        limit = limits.velocity if quantity == "velocity" else limits.acceleration
        found = _check_abs(listed, limit, f"listed {quantity}", names)
        if found:
            return found
    v, a, jerk = finite_differences(q, dt)
    # v row k ends at padded sample k+1 = trajectory sample k-2; a row k -> sample k-1; j row k -> sample k
    found = []
    for values, limit, quantity, offset, order in (
        (v, limits.velocity, "velocity (finite difference)", -2, 1),
        (a, limits.acceleration, "acceleration (finite difference)", -1, 2),
        (jerk, limits.jerk, "jerk (finite difference)", 0, 3),
    ):
        hit = _check_abs(values, limit, quantity, names, rounding_slack(q, order, dt))
        if hit:
            sample = min(max(hit.sample + offset, 0), q.shape[0] - 1)
            found.append(Violation(hit.quantity, hit.joint, sample, hit.value, hit.limit, hit.joint_name))
    if found:
        return min(found, key=lambda viol: viol.sample)
    return None if dq is None else _check_consistency(q, np.asarray(dq, dtype=float), limits, dt)
