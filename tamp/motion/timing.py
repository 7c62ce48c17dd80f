"""Jerk-limited timing of joint-space paths with ruckig (community edition), sampled at 1 kHz.

Two timings of a piecewise-linear path (waypoints):
- ``time_stop_at_waypoints``: each straight segment is a 1-DoF rest-to-rest ruckig problem in the
  segment parameter, so every sample lies exactly on the planned (collision-checked) segments.
- ``time_blended``: multi-DoF ruckig segments that pass through the interior waypoints with
  via-velocities; faster, but the samples leave the segments, so the sampled trajectory is
  re-checked (position bounds, ``is_valid``) and the stop timing is used when it fails.

Ruckig ignores ``max_position``, so position bounds are checked here. Segment durations are whole
multiples of the sample period (ruckig's discrete duration), so every segment starts and ends on
a sample and the concatenation starts and ends at rest.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from ruckig import (
    DurationDiscretization,
    InputParameter,
    Result,
    Ruckig,
    Synchronization,
    Trajectory,
)

from robots.limits import JointLimits
from tamp.motion.limit_check import first_violation
from tamp.motion.trajectory import BLENDED, DT, STOP_AT_WAYPOINTS, TimedTrajectory

IsValid = Callable[[np.ndarray], bool]
_OK = (Result.Working, Result.Finished)


def as_path(path: np.ndarray, limits: JointLimits) -> np.ndarray:
    """Waypoints as an (N, dof) array with repeated points removed."""
    pts = np.asarray(path, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != limits.dof or pts.shape[0] < 1:
        raise ValueError(f"path must be (N, {limits.dof}) waypoints, got shape {pts.shape}")
    keep = [0] + [k for k in range(1, len(pts)) if np.max(np.abs(pts[k] - pts[k - 1])) > 1e-12]
    return pts[keep]


def _segment_limits(d: np.ndarray, limits: JointLimits) -> tuple[float, float, float]:
    """Velocity, acceleration, jerk limits of the parameter s in q = p + s d (the tightest joint)."""
    mag = np.abs(d)
    moving = mag > 1e-15
    return (
        float(np.min(limits.velocity[moving] / mag[moving])),
        float(np.min(limits.acceleration[moving] / mag[moving])),
        float(np.min(limits.jerk[moving] / mag[moving])),
    )


def _solve(inp: InputParameter, dof: int, dt: float) -> Trajectory:
    inp.duration_discretization = DurationDiscretization.Discrete
    traj = Trajectory(dof)
    result = Ruckig(dof, dt).calculate(inp, traj)
    if result not in _OK:
        raise RuntimeError(f"ruckig could not time the segment: {result}")
    return traj


def sample_count(traj: Trajectory, dt: float) -> int:
    """How many ``dt`` samples a ruckig trajectory spans (its duration is a whole number of them)."""
    return int(round(traj.duration / dt))


def _phase_starts(prof) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration at the start of each of the 7 phases and at the end,
    integrated from the profile's start with its jerks: ruckig's own boundary states differ from
    that by ~1e-8, a step that is ~10 m/s^3 of finite-difference jerk at 1 kHz."""
    p, v, a = [float(prof.p[0])], [float(prof.v[0])], [float(prof.a[0])]
    for t, j in zip(prof.t, prof.j, strict=True):
        p.append(p[-1] + t * (v[-1] + t * (a[-1] / 2 + t * j / 6)))
        v.append(v[-1] + t * (a[-1] + t * j / 2))
        a.append(a[-1] + t * j)
    return np.array(p), np.array(v), np.array(a)


def _sample(traj: Trajectory, n: int, dt: float) -> np.ndarray:
    """States at t = dt, 2 dt, ..., n dt as an (n, 3, dof) array [position, velocity, acceleration].

    Evaluates ruckig's constant-jerk phases in numpy (ruckig's ``at_time`` per sample is ~100x
    slower from Python); falls back to ``at_time`` when a profile has a brake pre-phase.
    """
    times = np.arange(1, n + 1) * dt
    profiles = traj.profiles[0]
    if any(prof.brake.duration > 0 or prof.accel.duration > 0 for prof in profiles):
        return np.array([traj.at_time(t) for t in times])
    out = np.empty((n, 3, len(profiles)))
    for d, prof in enumerate(profiles):
        ends = np.cumsum(prof.t)
        k = np.minimum(np.searchsorted(ends, times, side="right"), 6)
        start = np.concatenate([[0.0], ends])[k]
        tau = times - start
        ps, vs, as_ = _phase_starts(prof)
        j = np.asarray(prof.j)[k]
        p0, v0, a0 = ps[k], vs[k], as_[k]
        past = times >= ends[-1]  # after the profile: hold its final state, moving at vf
        tau = np.where(past, times - ends[-1], tau)
        p0 = np.where(past, ps[7], p0)
        v0 = np.where(past, vs[7], v0)
        a0 = np.where(past, as_[7], a0)
        j = np.where(past, 0.0, j)
        out[:, 0, d] = p0 + tau * (v0 + tau * (a0 / 2 + tau * j / 6))
        out[:, 1, d] = v0 + tau * (a0 + tau * j / 2)
        out[:, 2, d] = a0 + tau * j
    return out


def _smooth_ramp(n: int) -> np.ndarray:
    """0 -> 1 over samples 1..n with zero slope and curvature at both ends (quintic smoothstep):
    the ~1e-8 drift a segment's samples end with is spread without a kink at the segment's ends
    (a linear ramp's kink is drift / (n dt^3) of finite-difference jerk: base drives broke their
    5 m/s^3 limit by up to 0.2 % and fell back to stop timing, 18 s instead of ~8 s)."""
    u = np.arange(1, n + 1) / n
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u))


def unit_trajectory(v: float, a: float, j: float, dt: float = DT, v0: float = 0.0, v1: float = 0.0) -> Trajectory:
    """The ruckig profile of s from 0 (moving at ``v0``) to 1 (moving at ``v1``; both at rest by
    default) within velocity ``v``, acceleration ``a`` and jerk ``j`` (:func:`unit_profile` samples it)."""
    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [float(v0)], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [1.0], [float(v1)], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    return _solve(inp, 1, dt)


def unit_profile(v: float, a: float, j: float, dt: float = DT, v0: float = 0.0, v1: float = 0.0) -> np.ndarray:
    """(n, 3) samples [s, ds, dds] at dt, 2 dt, ..., n dt of :func:`unit_trajectory`; the last
    exactly (1, v1, 0)."""
    return unit_samples(unit_trajectory(v, a, j, dt, v0, v1), v1, dt)


def unit_samples(prof: Trajectory, v1: float = 0.0, dt: float = DT) -> np.ndarray:
    """:func:`unit_profile`'s samples of a solved :func:`unit_trajectory` ``prof`` ending at ``v1``."""
    n = sample_count(prof, dt)
    s = _sample(prof, n, dt)[:, :, 0]
    s[:, 0] += _smooth_ramp(n) * (1.0 - s[-1, 0])  # end exactly at 1 without a step
    s[-1] = (1.0, float(v1), 0.0)
    return s


def time_stop_at_waypoints(path: np.ndarray, limits: JointLimits, dt: float = DT) -> TimedTrajectory:
    """Time ``path`` stopping at every waypoint; samples stay exactly on the straight segments."""
    pts = as_path(path, limits)
    qs, dqs, ddqs = [pts[:1]], [np.zeros((1, limits.dof))], [np.zeros((1, limits.dof))]
    for p0, p1 in zip(pts[:-1], pts[1:], strict=True):
        d = p1 - p0
        s = unit_profile(*_segment_limits(d, limits), dt)  # (n, [s, ds, dds])
        qs.append(p0 + np.outer(s[:, 0], d))
        qs[-1][-1] = p1
        dqs.append(np.outer(s[:, 1], d))
        ddqs.append(np.outer(s[:, 2], d))
    return TimedTrajectory(np.concatenate(qs), np.concatenate(dqs), np.concatenate(ddqs), dt,
                           STOP_AT_WAYPOINTS, waypoints=pts, requested=STOP_AT_WAYPOINTS)


VIA_MARGIN = 1e-9  # relative: via velocities stay this far inside the velocity limits


def via_velocities(pts: np.ndarray, limits: JointLimits, scale: float = 1.0) -> np.ndarray:
    """Velocities to pass the interior waypoints with: along the corner's bisector, slower at sharp corners.

    Magnitude: the fastest speed along the bisector that the velocity limits allow, times
    cos^2(corner angle / 2), capped by the speed reachable (at the acceleration limit) over the
    shorter neighbouring segment, times ``scale``. End points get zero.
    """
    vel = np.zeros_like(pts)
    for i in range(1, len(pts) - 1):
        a, b = pts[i] - pts[i - 1], pts[i + 1] - pts[i]
        la, lb = np.linalg.norm(a), np.linalg.norm(b)
        ua, ub = a / la, b / lb
        bis = ua + ub
        nb = np.linalg.norm(bis)
        if nb < 1e-9:
            continue
        t = bis / nb
        cos_half_sq = 0.5 * (1.0 + float(ua @ ub))
        mag = np.abs(t)
        moving = mag > 1e-12
        speed = float(np.min(limits.velocity[moving] / mag[moving]))
        acc = float(np.min(limits.acceleration[moving] / mag[moving]))
        reach = np.sqrt(acc * min(la, lb))
        # a hair inside the limits: on the binding axis t * speed can round past the limit and ruckig
        # refuses the target ("target velocity -1.000000 ... undercuts its minimum velocity limit
        # -1.000000": a crash on generated scene n12 H5 seed 9241)
        cap = limits.velocity * (1.0 - VIA_MARGIN)
        vel[i] = np.clip(t * scale * cos_half_sq * min(speed, reach), -cap, cap)
    return vel


def blended_segments(pts: np.ndarray, vias: np.ndarray, limits: JointLimits, dt: float,
                     accs: np.ndarray | None = None) -> tuple[list[Trajectory] | None, str]:
    """The multi-DoF ruckig segments through ``pts`` with velocities ``vias`` and accelerations
    ``accs`` (zero by default), or None and why (a segment leaves the position bounds); raises
    RuntimeError when ruckig times none."""
    dof = limits.dof
    accs = np.zeros_like(vias) if accs is None else accs
    out = []
    for i in range(len(pts) - 1):
        inp = InputParameter(dof)
        inp.synchronization = Synchronization.Time
        inp.current_position, inp.target_position = pts[i].tolist(), pts[i + 1].tolist()
        inp.current_velocity, inp.target_velocity = vias[i].tolist(), vias[i + 1].tolist()
        inp.current_acceleration, inp.target_acceleration = accs[i].tolist(), accs[i + 1].tolist()
        inp.max_velocity = limits.velocity.tolist()
        inp.max_acceleration = limits.acceleration.tolist()
        inp.max_jerk = limits.jerk.tolist()
        traj = _solve(inp, dof, dt)
        lo, hi = zip(*((e.min, e.max) for e in traj.position_extrema), strict=True)
        if np.any(np.array(lo) < limits.position_min) or np.any(np.array(hi) > limits.position_max):
            return None, f"segment {i} leaves the position bounds"
        out.append(traj)
    return out, ""


def blended_samples(pts: np.ndarray, vias: np.ndarray, limits: JointLimits, dt: float,
                     accs: np.ndarray | None = None, segments: list[Trajectory] | None = None):
    """Sample multi-DoF ruckig segments through ``pts`` with velocities ``vias`` and accelerations
    ``accs`` (zero by default): :func:`blended_segments`, or ``segments`` when solved already."""
    dof = limits.dof
    accs = np.zeros_like(vias) if accs is None else accs
    if segments is None:
        segments, reason = blended_segments(pts, vias, limits, dt, accs)
        if segments is None:
            return None, reason
    qs, dqs, ddqs = [pts[:1]], [np.zeros((1, dof))], [np.zeros((1, dof))]
    for i, traj in enumerate(segments):
        n = sample_count(traj, dt)
        samples = _sample(traj, n, dt)  # (n, 3, dof)
        # the samples end within ~1e-8 of the target: spread that error over the segment instead of
        # stepping onto the waypoint in the last sample (with _phase_starts: a 1e-8 m step is ~10 m/s^3
        # of finite-difference jerk at 1 kHz, which sent 12 of 700 drives to stop timing, 18 s, not 6.5 s),
        # smoothly (_smooth_ramp)
        samples[:, 0] += np.outer(_smooth_ramp(n), pts[i + 1] - samples[-1, 0])
        samples[-1] = (pts[i + 1], vias[i + 1], accs[i + 1])
        qs.append(samples[:, 0])
        dqs.append(samples[:, 1])
        ddqs.append(samples[:, 2])
    return (np.concatenate(qs), np.concatenate(dqs), np.concatenate(ddqs)), ""


def first_invalid_sample(q: np.ndarray, is_valid: IsValid, resolution: float) -> int | None:
    """Index of the first invalid sample, checking samples no more than ``resolution`` apart (L2):
    after a checked sample j, the next one checked is the last before the path first moves more
    than ``resolution`` from q[j] (or the final sample). (Distances are row norms of a window, which
    may differ from a lone vector's norm in the last bit: an exact tie with ``resolution`` can fall
    either way.)"""
    if not is_valid(q[0]):
        return 0
    j, last = 0, len(q) - 1
    while j < last:
        j = _next_to_check(q, j, resolution)
        if not is_valid(q[j]):
            return j
    return None


CHECK_WINDOW = 64  # samples compared with the last checked one at a time (a check is ~20 samples on)


def _next_to_check(q: np.ndarray, j: int, resolution: float) -> int:
    """The first k > j whose successor is more than ``resolution`` from q[j], else the last index."""
    last = len(q) - 1
    for lo in range(j + 1, last, CHECK_WINDOW):
        hi = min(lo + CHECK_WINDOW, last)
        far = np.flatnonzero(np.linalg.norm(q[lo + 1:hi + 1] - q[j], axis=1) > resolution)
        if far.size:
            return lo + int(far[0])
    return last


def time_blended(
    path: np.ndarray,
    limits: JointLimits,
    is_valid: IsValid | None = None,
    resolution: float = 0.02,
    dt: float = DT,
) -> TimedTrajectory:
    """Blend through the waypoints; fall back to stop-at-waypoints when the blend is not safe.

    Checks: ruckig solves every segment, samples stay in the position bounds and every 1 ms sample
    is inside the velocity/acceleration/jerk limits, the blend is faster than stopping, and
    ``is_valid`` holds on samples at most ``resolution`` apart. ``note`` on the result names the
    reason for a fallback.
    """
    pts = as_path(path, limits)
    if len(pts) <= 2:
        traj = time_stop_at_waypoints(pts, limits, dt)
        return TimedTrajectory(traj.q, traj.dq, traj.ddq, dt, BLENDED, "", pts, BLENDED)
    safe = time_stop_at_waypoints(pts, limits, dt)
    reason = ""
    try:
        sampled, reason = blended_samples(pts, via_velocities(pts, limits), limits, dt)
    except RuntimeError as exc:
        sampled, reason = None, str(exc)
    if sampled is not None:
        q, dq, ddq = sampled
        bad = first_violation(q, dq, ddq, limits, dt)
        if bad is not None:
            reason = f"blend breaks a limit: {bad.message(dt)}"
        elif len(q) >= safe.samples:
            reason = f"blend is not faster ({(len(q) - 1) * dt:.3f} s vs {safe.duration:.3f} s)"
        elif is_valid is not None and (k := first_invalid_sample(q, is_valid, resolution)) is not None:
            reason = f"blend collides at t={k * dt:.3f} s"
        else:
            return TimedTrajectory(q, dq, ddq, dt, BLENDED, "", pts, BLENDED)
    return TimedTrajectory(safe.q, safe.dq, safe.ddq, dt, STOP_AT_WAYPOINTS, reason, pts, BLENDED)


def time_blended_or_stop(path: np.ndarray, limits: JointLimits, is_valid: IsValid | None = None,
                         resolution: float = 0.02, dt: float = DT) -> TimedTrajectory:
    """:func:`time_blended`, or stop-at-waypoint timing (noted) when ruckig refuses a blended
    segment's inputs, so a rounding corner case costs time instead of the run."""
    from ruckig import RuckigError

    try:
        return time_blended(path, limits, is_valid=is_valid, resolution=resolution, dt=dt)
    except RuckigError as exc:
        stop = time_stop_at_waypoints(path, limits, dt)
        note = f"blend refused by ruckig ({str(exc).strip().splitlines()[-1][:80]}): stop timing"
        return TimedTrajectory(stop.q, stop.dq, stop.ddq, dt, stop.timing, note, stop.waypoints, BLENDED)
