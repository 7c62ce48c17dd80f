"""TOPP-RA durations of the same paths, as the time-optimality reference for the ruckig timings.

TOPP-RA (``toppra``) is time-optimal along a given geometric path under velocity and
acceleration limits (no jerk). Two references:
- ``toppra_segments_duration``: the exact piecewise-linear path; a path with corners must stop at
  every corner, so this is the optimum for the stop-at-waypoints timing (jerk ignored).
- ``toppra_spline_duration``: a cubic spline through the waypoints (a smooth, blended path), the
  reference for the blended timing; it leaves the segments, as the blended timing does.
"""

from __future__ import annotations

import numpy as np

from robots.limits import JointLimits

_GRIDPOINTS = 201


def _toppra_duration(path, limits: JointLimits, gridpoints: np.ndarray) -> float:
    import toppra as ta
    import toppra.constraint as constraint

    vel = constraint.JointVelocityConstraint(np.c_[-limits.velocity, limits.velocity])
    acc = constraint.JointAccelerationConstraint(
        np.c_[-limits.acceleration, limits.acceleration],
        discretization_scheme=constraint.DiscretizationType.Interpolation,
    )
    inst = ta.algorithm.TOPPRA([vel, acc], path, parametrizer="ParametrizeConstAccel", gridpoints=gridpoints)
    traj = inst.compute_trajectory(0.0, 0.0)
    if traj is None:
        raise RuntimeError("TOPP-RA found no parameterisation of the path")
    return float(traj.duration)


def _quiet_toppra() -> None:
    import logging

    logging.getLogger("toppra").setLevel(logging.WARNING)


def toppra_spline_duration(waypoints: np.ndarray, limits: JointLimits) -> float:
    """Time-optimal duration (vel/acc limits) along a chord-length cubic spline through the waypoints."""
    import toppra as ta

    _quiet_toppra()
    pts = np.asarray(waypoints, dtype=float)
    chord = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    keep = np.r_[True, np.diff(chord) > 1e-12]
    pts, chord = pts[keep], chord[keep]
    if len(pts) < 2:
        return 0.0
    path = ta.SplineInterpolator(chord / chord[-1], pts)
    return _toppra_duration(path, limits, np.linspace(0.0, 1.0, _GRIDPOINTS))


def toppra_segments_duration(waypoints: np.ndarray, limits: JointLimits) -> float:
    """Time-optimal duration (vel/acc limits) along the straight segments, at rest at each corner."""
    import toppra as ta

    _quiet_toppra()
    pts = np.asarray(waypoints, dtype=float)
    total = 0.0
    for p0, p1 in zip(pts[:-1], pts[1:], strict=True):
        if np.max(np.abs(p1 - p0)) <= 1e-12:
            continue
        line = ta.SplineInterpolator([0.0, 1.0], np.stack([p0, p1]), bc_type="natural")
        total += _toppra_duration(line, limits, np.linspace(0.0, 1.0, _GRIDPOINTS))
    return total
