"""Re-time an exported motion at scaled limits (a cautious first run) without replanning its path.

The planned waypoints are in each JSON file's header. A stop-at-waypoints motion is re-timed with
ruckig on the same straight segments at the scaled limits, so every new sample lies on the
collision-checked path. A blended motion is re-blended with ruckig at the scaled limits (through the same waypoints, with the
run's via velocities x S) and kept only if every new sample stays within :data:`PATH_TOLERANCE` of the simulated blend (the curve the
simulator checked for collisions); with the default acceleration scale (S^2) the blend is the same
curve in slow motion and passes, otherwise it falls back to stop-at-waypoints timing on the
planned segments, and the trajectory's note says why. A blended motion that passes through no
interior waypoint (a Cartesian line timed along the line), or, with the accelerations scaled as the
speed squared, one whose re-solved blend leaves it (a motion joined with its lines), is replayed as
the same curve in slow motion (:func:`slow_motion`) where the scaled limits hold.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from robots.limits import JointLimits
from tamp.errors import TampInputError
from tamp.motion.limit_check import first_violation
from tamp.motion.trajectory import BLENDED, DT, STOP_AT_WAYPOINTS, TimedTrajectory
from tamp.motion.trajectory_file import LoadedTrajectory

SLOW_MOTION_MARGINS = (1.0, 0.98, 0.95, 0.9)  # of the speed scale a slow-motion replay tries (the resampling's
# rounding can take a curve timed at the full limits a hair past the scaled ones: a lift, transfer and
# lowering joined into one motion, replayed at 0.25, broke the jerk limit by 0.6 % at 0.95)
PATH_TOLERANCE = 1e-3  # rad (or m), Euclidean over the joints: how far a re-timed blend may leave the simulated one


def path_deviation(q: np.ndarray, reference: np.ndarray) -> float:
    """Largest distance from a sample of ``q`` to the polyline through the ``reference`` samples."""
    ref = np.asarray(reference, dtype=float)
    if len(ref) < 2:
        return float(np.max(np.linalg.norm(q - ref[0], axis=1)))
    _, idx = cKDTree(ref).query(q)
    best = np.full(len(q), np.inf)
    for lo in (idx - 1, idx):  # the segments on both sides of the nearest reference sample
        lo = np.clip(lo, 0, len(ref) - 2)
        a, b = ref[lo], ref[lo + 1]
        d = b - a
        denom = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
        t = np.clip(np.einsum("ij,ij->i", q - a, d) / denom, 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(q - (a + t[:, None] * d), axis=1))
    return float(np.max(best))


def waypoints_of(traj: LoadedTrajectory) -> np.ndarray:
    """The planned waypoints from the JSON header; they must start and end where the samples do."""
    wps = np.asarray(traj.header.get("waypoints") or [], dtype=float)
    if wps.ndim != 2 or wps.shape[0] < 1 or wps.shape[1] != traj.q.shape[1]:
        raise TampInputError(
            f"{traj.path}: no planned waypoints in the header (exported before waypoints were kept?); "
            "re-export the run with `tamp run --export DIR`"
        )
    for name, k in (("first", 0), ("last", -1)):
        if np.max(np.abs(wps[k] - traj.q[k])) > 1e-9:
            raise TampInputError(f"{traj.path}: the {name} waypoint is not the {name} sample")
    return wps


def _run_vias(traj: LoadedTrajectory, wps: np.ndarray) -> np.ndarray | None:
    """The velocities the run's blend passed its interior waypoints with (a blend passes them exactly)."""
    vias = np.zeros_like(wps)
    for i in range(1, len(wps) - 1):
        dist = np.linalg.norm(traj.q - wps[i], axis=1)
        k = int(np.argmin(dist))
        if dist[k] > 1e-9:
            return None
        vias[i] = traj.dq[k]
    return vias


def slow_motion(q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, speed: float, dt: float = DT):
    """The sampled curve replayed ``speed`` (<= 1) times as fast: q(t * s) resampled every ``dt``
    (quintic Hermite on the samples' positions, velocities and accelerations, so the replay's
    finite-difference jerk is the curve's x s^3), velocities x s, accelerations x s^2, with s at
    most ``speed`` so the replay ends on a sample; the same curve, at rest at both ends."""
    n_old = len(q) - 1
    n_new = max(1, int(np.ceil(n_old / speed - 1e-9)))
    x = np.arange(n_new + 1) * (n_old / n_new)  # old sample index of each new sample
    i = np.minimum(np.floor(x).astype(int), n_old - 1)
    f = (x - i)[:, None]
    f2, f3, f4, f5 = f**2, f**3, f**4, f**5
    p0, p1 = q[i], q[i + 1]
    v0, v1 = dq[i] * dt, dq[i + 1] * dt
    a0, a1 = ddq[i] * dt * dt, ddq[i + 1] * dt * dt
    pos = ((1 - 10 * f3 + 15 * f4 - 6 * f5) * p0 + (f - 6 * f3 + 8 * f4 - 3 * f5) * v0
           + 0.5 * (f2 - 3 * f3 + 3 * f4 - f5) * a0 + 0.5 * (f3 - 2 * f4 + f5) * a1
           + (-4 * f3 + 7 * f4 - 3 * f5) * v1 + (10 * f3 - 15 * f4 + 6 * f5) * p1)
    vel = ((-30 * f2 + 60 * f3 - 30 * f4) * (p0 - p1) + (1 - 18 * f2 + 32 * f3 - 15 * f4) * v0
           + 0.5 * (2 * f - 9 * f2 + 12 * f3 - 5 * f4) * a0 + 0.5 * (3 * f2 - 8 * f3 + 5 * f4) * a1
           + (-12 * f2 + 28 * f3 - 15 * f4) * v1)
    acc = ((-60 * f + 180 * f2 - 120 * f3) * (p0 - p1) + (-36 * f + 96 * f2 - 60 * f3) * v0
           + 0.5 * (2 - 18 * f + 36 * f2 - 20 * f3) * a0 + 0.5 * (6 * f - 24 * f2 + 20 * f3) * a1
           + (-24 * f + 84 * f2 - 60 * f3) * v1)
    s = n_old / n_new
    q_new, dq_new, ddq_new = pos, s * vel / dt, s * s * acc / (dt * dt)
    q_new[0], q_new[-1] = q[0], q[-1]
    dq_new[[0, -1]] = 0.0
    ddq_new[[0, -1]] = 0.0
    return q_new, dq_new, ddq_new


def _blend(traj: LoadedTrajectory, wps: np.ndarray, limits: JointLimits, speed: float, uniform: bool = True):
    """The run's blend re-solved at ``limits`` with its via velocities x ``speed``; (q, dq, ddq) or a reason.
    A curve that does not pass through its interior waypoints (a Cartesian line timed along the
    line, tamp.motion.line_timing), or whose re-solved blend leaves it (a motion joined with its
    lines, tamp.motion.line_join, that passes through a short line's few waypoints but is no
    blend of straight segments between them; only when the accelerations scale as the speed
    squared, ``uniform``), is replayed slower as it is (:func:`slow_motion`), where that keeps the
    limits."""
    from tamp.motion.timing import blended_samples, time_blended

    vias = _run_vias(traj, wps)
    sampled, reason = None, ""
    if vias is not None:
        try:
            sampled, reason = blended_samples(wps, vias * speed, limits, DT)
        except RuntimeError as exc:
            sampled, reason = None, str(exc)
        if sampled is not None and (bad := first_violation(*sampled, limits, DT)) is not None:
            sampled, reason = None, f"blend breaks a limit: {bad.message(DT)}"
        if not uniform or (sampled is not None and path_deviation(sampled[0], traj.q) <= PATH_TOLERANCE):
            return sampled, reason
    for margin in SLOW_MOTION_MARGINS if speed <= 1.0 else ():
        slowed = slow_motion(traj.q, traj.dq, traj.ddq, speed * margin)
        if first_violation(*slowed, limits, DT) is None:
            return slowed, ""
    if vias is None:  # not the executor's blend through these waypoints: blend afresh
        fresh = time_blended(wps, limits)
        return ((fresh.q, fresh.dq, fresh.ddq), "") if fresh.timing == BLENDED else (None, fresh.note)
    return sampled, reason


def _timed(traj: LoadedTrajectory, wps: np.ndarray, timing: str, limits: JointLimits,
           speed: float = 1.0, uniform: bool = True) -> TimedTrajectory:
    """The planned path timed at ``limits`` the way ``timing`` says (a blend only within PATH_TOLERANCE)."""
    from tamp.motion.timing import time_stop_at_waypoints

    if timing not in (STOP_AT_WAYPOINTS, BLENDED):
        raise TampInputError(f"{traj.path}: timing {timing!r}: expected {STOP_AT_WAYPOINTS} or {BLENDED}")
    stop = time_stop_at_waypoints(wps, limits)
    if timing == STOP_AT_WAYPOINTS or len(wps) <= 2:
        return TimedTrajectory(stop.q, stop.dq, stop.ddq, DT, timing, "", wps, timing)
    sampled, note = _blend(traj, wps, limits, speed, uniform)
    if sampled is None:
        note = f"re-timed with stops: {note}"
    elif (dev := path_deviation(sampled[0], traj.q)) > PATH_TOLERANCE:
        note = (f"re-timed with stops: the blend at these limits leaves the simulated one by "
                f"{dev:.2g} > {PATH_TOLERANCE:g}")
    else:
        return TimedTrajectory(*sampled, DT, BLENDED, "", wps, BLENDED)
    return TimedTrajectory(stop.q, stop.dq, stop.ddq, DT, STOP_AT_WAYPOINTS, note, wps, BLENDED)


def timed_within(traj: LoadedTrajectory, robot: JointLimits) -> JointLimits:
    """The limits the run timed ``traj`` within: its header's when they are the robot's slowed
    (a drive or an arm motion carrying a friction-held stack records the slowed limits it was
    timed with), else the robot's."""
    data = traj.header.get("limits")
    if not isinstance(data, dict):
        return robot
    try:
        lim = JointLimits.from_dict(data, where=f"{traj.path}: header limits")
    except (TampInputError, ValueError, KeyError, TypeError):
        return robot
    if lim.dof != robot.dof:
        return robot
    pairs = [(lim.velocity, robot.velocity), (lim.acceleration, robot.acceleration), (lim.jerk, robot.jerk)]
    within = all(np.all(a <= b * (1 + 1e-12)) for a, b in pairs)
    slower = any(np.any(a < b * (1 - 1e-9)) for a, b in pairs)
    return lim if within and slower else robot


def run_slowdown(traj: LoadedTrajectory, timing: str, robot: JointLimits) -> float:
    """How much slower than the robot's limits allow the run timed this motion (1 = not slowed).

    The executor slows some motions below the robot's limits (drives carrying friction-held
    stacks are held to a friction-derived acceleration); re-timing scales from that slower
    timing, so a scaled motion is never faster, relative to its run, than the scales say.
    """
    wps = waypoints_of(traj)
    fastest = _timed(traj, wps, timing, robot).duration
    if traj.duration <= fastest + 0.002 * (len(wps) - 1) + 1e-9:  # ruckig's 1 ms rounding per segment
        return 1.0
    return fastest / traj.duration


def retime(traj: LoadedTrajectory, timing: str, robot: JointLimits, speed_scale: float,
           accel_scale: float | None = None) -> tuple[TimedTrajectory, JointLimits]:
    """``traj``'s path re-timed at the robot's limits x (S, A), relative to the run's own timing:
    from the slowed limits its header records (:func:`timed_within`), else from the robot's slowed
    by how much slower the run timed it (:func:`run_slowdown`).

    Returns the trajectory and the limits it was timed at; raises TampInputError when it breaks them.
    """
    wps = waypoints_of(traj)
    if len(wps) == 1:
        raise TampInputError(f"{traj.path}: a motion needs at least 2 waypoints")
    recorded = timed_within(traj, robot)
    from_header = recorded is not robot
    if from_header:
        robot, k = recorded, 1.0
    else:
        k = run_slowdown(traj, timing, robot)
    accel = speed_scale**2 if accel_scale is None else accel_scale
    limits = robot.scaled(speed_scale * k, accel * k * k) if k < 1.0 or accel_scale is not None \
        else robot.scaled(speed_scale * k)
    uniform = accel_scale is None or math.isclose(accel_scale, speed_scale**2, rel_tol=1e-9)
    out = _timed(traj, wps, timing, limits, speed_scale * k, uniform=uniform)
    if k < 1.0 or from_header:
        note = (f"slowed x{k:.3f} in the run; scaled from that" if k < 1.0 else
                "timed in the run within the slowed limits its header records; scaled from them")
        note += f"; {out.note}" if out.note else ""
        out = TimedTrajectory(out.q, out.dq, out.ddq, DT, out.timing, note, wps, out.requested)
    bad = first_violation(out.q, out.dq, out.ddq, limits, DT)
    if bad is not None:
        raise TampInputError(f"{traj.path}: re-timed trajectory breaks the scaled limits: {bad.message(DT)}")
    return out, limits


def as_timed(traj: LoadedTrajectory, timing: str) -> TimedTrajectory:
    """A read-back trajectory as it is (no re-timing), with its header's waypoints when present."""
    wps = np.asarray(traj.header.get("waypoints") or np.zeros((0, 0)), dtype=float)
    return TimedTrajectory(traj.q, traj.dq, traj.ddq, DT, timing or STOP_AT_WAYPOINTS,
                           str(traj.header.get("fallback_reason") or ""), wps,
                           str(traj.header.get("requested_timing") or timing or STOP_AT_WAYPOINTS))
