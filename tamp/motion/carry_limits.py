"""How fast a base may accelerate while carrying a friction-held stack, and base timing at that limit.

A rider sits on the object below it by friction only. Its support can push it along with at most
``mu_eff * g`` before it slides, where PyBullet combines two bodies' friction coefficients as their
product (``mu_eff = mu_rider * mu_support``: 0.25 for two 0.5 catalogue objects, so 2.45 m/s^2).
Measured in physics (``scripts/carry_slip.py``, BENCHMARKS.md "Carrying stacks": 2 m straight
carries of four stack geometries at friction 0.3 / 0.5 / 0.8): riders stay within 1 mm up to
0.8-0.9 x ``mu_eff * g`` and slide tens of mm just above it (at friction 0.3: fine at 0.8 m/s^2,
34-38 mm at 1.0 m/s^2, ``mu_eff * g`` = 0.88 m/s^2). :data:`CARRY_SAFETY` keeps 0.75 of it. A
second bound does not depend on friction: a heavy stack (the 6-high chain, 3.3 kg) makes the held
arm overshoot above a commanded 1.75 m/s^2 (the held object's measured peak: 1.79 m/s^2 at 1.75,
3.1 at 2.0, 5.3 at 2.25, 6.7 at 2.5, where its riders slid 4-8 mm even at friction 0.8);
:data:`TRACKING_LIMIT` caps the commanded value there.

The limit bounds the *held object's* horizontal acceleration, which is what the riders feel:
for a base moving (x, y, yaw) with the stack at base-frame offset r, the held point accelerates
with ``a_base + yaw'' J R r - yaw'^2 R r``; a blended base motion that turns while it drives
adds those terms to the linear ones (up to 2.6 m/s^2 at the base's own limits with the stack
0.8 m ahead), so limiting each axis alone is not enough. :func:`carry_timing` times a base path
blended within the base's limits and slows it where the held point's peak is above the limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robots.limits import JointLimits
from tamp.motion.level import tilt_sines
from tamp.motion.timing import (
    IsValid,
    first_invalid_sample,
    time_blended_or_stop,
    time_stop_at_waypoints,
)
from tamp.motion.trajectory import BLENDED, DT, TimedTrajectory

G = 9.81  # m/s^2
CARRY_SAFETY = 0.75  # fraction of mu_eff * g allowed (measured fine up to 0.8-0.9: module docstring)
TRACKING_LIMIT = 1.75  # m/s^2: the highest tested at which a held 6-high stack tracks (peak +3 %)
RESCALE_ROUNDS = 6  # re-timings at most: the 1 ms grid and the blend's via velocities make s^2 inexact


@dataclass(frozen=True)
class CarryLimit:
    """A carried stack's bound: the held object's base-frame offset (x, y) and its acceleration limit."""

    offset: tuple[float, float]
    max_acceleration: float

    def __post_init__(self) -> None:
        if not self.max_acceleration > 0:
            raise ValueError(f"carry acceleration limit {self.max_acceleration}: must be > 0")


def friction_acceleration_limit(mu_rider: float, mu_support: float, safety: float = CARRY_SAFETY) -> float:
    """The horizontal acceleration (m/s^2) a rider on a support tolerates: safety * mu_r * mu_s * g."""
    if not (mu_rider > 0 and mu_support > 0 and 0 < safety <= 1):
        raise ValueError(f"friction {mu_rider}, {mu_support} and safety {safety}: need mu > 0 and 0 < safety <= 1")
    return safety * mu_rider * mu_support * G


def stack_acceleration_limit(frictions: list[float] | tuple[float, ...], safety: float = CARRY_SAFETY,
                             cap: float = TRACKING_LIMIT) -> float:
    """The tightest :func:`friction_acceleration_limit` up a stack (frictions bottom first, >= 2),
    at most ``cap``."""
    if len(frictions) < 2:
        raise ValueError("a stack with riders has at least two objects")
    return min(cap, *(friction_acceleration_limit(up, low, safety) for low, up in zip(frictions, frictions[1:], strict=False)))


def scaled_base_limits(limits: JointLimits, linear_acceleration: float) -> JointLimits:
    """Base limits with the x and y acceleration set to ``linear_acceleration`` and their jerk scaled
    with it (the same ramp-up time); yaw and velocities unchanged."""
    acc = limits.acceleration.copy()
    jerk = limits.jerk.copy()
    for k in (0, 1):
        jerk[k] *= linear_acceleration / acc[k]
        acc[k] = linear_acceleration
    return JointLimits(limits.names, limits.position_min, limits.position_max, limits.velocity, acc, jerk,
                       f"{limits.source}; linear acceleration {linear_acceleration:g} m/s^2", limits.wrap)


def held_point_acceleration(traj: TimedTrajectory, offset: tuple[float, float]) -> np.ndarray:
    """Horizontal acceleration magnitude (m/s^2) per sample of the point at base-frame ``offset``."""
    yaw, w = traj.q[:, 2], traj.dq[:, 2]
    alpha = traj.ddq[:, 2]
    c, s = np.cos(yaw), np.sin(yaw)
    rx, ry = offset
    px, py = c * rx - s * ry, s * rx + c * ry  # R r in the world
    ax = traj.ddq[:, 0] - alpha * py - w * w * px
    ay = traj.ddq[:, 1] + alpha * px - w * w * py
    return np.hypot(ax, ay)


def _axes_scaled(limits: JointLimits, s: float, axes: tuple[int, ...], velocity: bool) -> JointLimits:
    """Limits with ``axes`` slowed: acceleration x s^2, jerk x s^3, and velocity x s if ``velocity``."""
    f = np.ones(limits.dof)
    f[list(axes)] = s
    return JointLimits(limits.names, limits.position_min, limits.position_max,
                       limits.velocity * (f if velocity else 1.0), limits.acceleration * f**2, limits.jerk * f**3,
                       f"{limits.source}; axes {axes} x {s:g}", limits.wrap)


def _uniform_scaled(limits: JointLimits, s: float) -> JointLimits:
    """Every axis slowed in time (the same path, accelerations x s^2 exactly)."""
    return limits.scaled(s)


def _acceleration_scaled(limits: JointLimits, s: float) -> JointLimits:
    """Gentler acceleration and jerk on every axis, the same top speeds (long drives keep cruising)."""
    return _axes_scaled(limits, s, (0, 1, 2), velocity=False)


def _yaw_scaled(limits: JointLimits, s: float) -> JointLimits:
    """Only the turning slowed: a stack held ahead of the base swings with yaw acceleration and rate."""
    return _axes_scaled(limits, s, (2,), velocity=True)


def _within(timer, limits: JointLimits, carry: CarryLimit, scaler
            ) -> tuple[TimedTrajectory, float, float, JointLimits] | None:
    """``timer(limits)`` slowed by ``scaler`` until the held point's peak is within ``carry``:
    (trajectory, speed scale, peak, the limits it was timed within), or None if
    :data:`RESCALE_ROUNDS` re-timings do not get there."""
    scale = 1.0
    for _ in range(RESCALE_ROUNDS + 1):
        traj, used = timer(limits if scale == 1.0 else scaler(limits, scale))
        peak = float(held_point_acceleration(traj, carry.offset).max())
        if peak <= carry.max_acceleration:
            return traj, scale, peak, used
        scale *= min(0.995, float(np.sqrt(carry.max_acceleration / peak)))
    return None


def carry_timing(path: np.ndarray, limits: JointLimits, carry: CarryLimit, is_valid: IsValid | None = None,
                 resolution: float = 0.02, dt: float = DT) -> tuple[TimedTrajectory, JointLimits]:
    """The fastest of blended timing (:func:`tamp.motion.timing.time_blended`, with its limit checks
    and stop fallback) and stop-at-waypoint timing, each slowed (the turning only, the accelerations
    only, or all axes in time) until the held point's peak acceleration is within ``carry``; and
    the slowed limits it was timed within (what an export records, so a re-timing starts from them).
    Stop timing slowed in time always gets there.

    The slowing is searched on the limits alone; ``is_valid`` re-checks only the blends chosen,
    fastest first (a blend that collides gives way to the next option; stop timing stays on the
    checked path). Re-checking every trial blend was 5 of a 15-object run's 55 CPU seconds."""
    def blend(lim):
        traj = time_blended_or_stop(path, lim, None, resolution, dt)
        if traj.fell_back and "breaks a limit" in traj.note:  # often by a rounding hair at this scale:
            lim = lim.scaled(0.998)
            traj = time_blended_or_stop(path, lim, None, resolution, dt)
        return traj, lim

    def stop(lim):
        return time_stop_at_waypoints(path, lim, dt), lim

    tries = [(blend, _yaw_scaled), (blend, _acceleration_scaled), (blend, _uniform_scaled),
             (stop, _acceleration_scaled), (stop, _uniform_scaled)]
    options = sorted((o for o in (_within(t, limits, carry, sc) for t, sc in tries) if o is not None),
                     key=lambda o: o[0].samples)
    collided = ""
    for option in options:
        traj = option[0]
        if traj.timing == BLENDED and is_valid is not None:
            k = first_invalid_sample(traj.q, is_valid, resolution)
            if k is not None:
                collided = collided or f"blend collides at t={k * traj.dt:.3f} s"
                continue
        break
    else:  # pragma: no cover - the stop options are always there, and stop timing is not re-checked
        raise RuntimeError(f"no base timing keeps the held point within {carry.max_acceleration} m/s^2")
    traj, scale, peak, used = option
    note = f"carry: held point peak {peak:.2f} m/s^2 (limit {carry.max_acceleration:.2f}), speed scale {scale:.3f}"
    return TimedTrajectory(traj.q, traj.dq, traj.ddq, traj.dt, traj.timing,
                           "; ".join(x for x in (collided, traj.note, note) if x), traj.waypoints, BLENDED), used


def carry_limit_of(world) -> CarryLimit | None:
    """The :class:`CarryLimit` of what ``world`` holds now (None without riders): the held object's
    offset in the base frame and the friction limit up its stack (riders in stacking order)."""
    g = world.grasp
    if g is None or not g.riders:
        return None
    chain = [g.object_id, *g.riders]
    frictions = [float(world.objects[o].spec.friction) for o in chain]
    base = world.robot.base_pose()
    held = world.object_pose(g.object_id)[:2, 3] - base[:2]
    c, s = np.cos(base[2]), np.sin(base[2])
    offset = (float(c * held[0] + s * held[1]), float(-s * held[0] + c * held[1]))
    return CarryLimit(offset, stack_acceleration_limit(frictions))


ARM_STRIDE = 4  # samples between the held object's poses for the finite-difference acceleration (4 ms)
MAX_CARRY_TILT = 0.5  # share of the limit the held object's tilt alone may use (the rest is for motion)

PosesAt = Callable[[np.ndarray], list[np.ndarray]]  # arm joints -> 4x4 world poses of the stack's objects


def allowed_tilt_sine(carry: CarryLimit) -> float:
    """The sine of the largest tilt of a stack's objects that :func:`arm_carry_timing` accepts:
    the downhill pull ``g sin(tilt)`` may use :data:`MAX_CARRY_TILT` of the friction limit."""
    return min(0.99, MAX_CARRY_TILT * carry.max_acceleration / G)


class RiderSlipError(RuntimeError):
    """No timing of an arm path keeps friction-held riders on the object below them."""


def held_object_demand(traj: TimedTrajectory, poses_at: PosesAt, stride: int = ARM_STRIDE) -> tuple[float, float]:
    """(peak, static) friction demand (m/s^2) on the riders of a stack held along an arm trajectory.

    ``poses_at(q)`` gives the 4x4 world poses, at arm joints ``q``, of the points to watch: the
    held object and each rider (a rider off the wrist's axis feels a turn's acceleration). A rider
    slides when its support's horizontal acceleration plus the downhill pull of a tilted support
    (``g sin(tilt)``) exceeds what friction gives, which grows with the support's upward
    acceleration (``mu (g + a_z)``); the demand is that sum divided by ``1 + a_z / g``, comparable with
    :class:`CarryLimit`'s ``max_acceleration``, the worst over the watched points. ``static`` is the
    tilt term alone (time cannot slow it)."""
    idx = np.unique(np.r_[np.arange(0, traj.samples, stride), traj.samples - 1])
    poses = np.array([poses_at(traj.q[k]) for k in idx])  # (samples, points, 4, 4)
    tilt = tilt_sines(poses[:, :, :3, 2]) * G
    static = float(tilt.max())
    if len(idx) < 3:
        return static, static
    p, t = poses[:, :, :3, 3], idx * traj.dt
    v = np.gradient(p, t, axis=0)
    a = np.gradient(v, t, axis=0)
    demand = (np.hypot(a[..., 0], a[..., 1]) + tilt) / np.maximum(0.05, 1.0 + a[..., 2] / G)
    return float(demand.max()), static


TORQUE_SAFETY = 0.8  # share of the datasheet joint torques a carrying arm motion may ask (the rest
# is the position controller's corrections); the hold alone may ask as much, the motion is then slowed to it
TorquesAt = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]  # (q, dq, ddq) -> arm joint torques, Nm


class TorqueLimitError(RuntimeError):
    """The arm cannot hold the stack at some configuration of the path, at any speed."""


@dataclass(frozen=True)
class TorqueDemand:
    """Joint torques along a trajectory as signed shares of the limits, (samples, joints): moving
    along it and holding still at the same samples (gravity alone, which no timing slows)."""

    moving: np.ndarray
    static: np.ndarray

    @property
    def peak(self) -> float:
        return float(np.abs(self.moving).max())

    @property
    def hold(self) -> float:
        return float(np.abs(self.static).max())

    @property
    def hold_joint(self) -> int:
        """The joint (1-7) whose hold is the largest share of its limit."""
        return int(np.unravel_index(np.abs(self.static).argmax(), self.static.shape)[1]) + 1

    def speed_squared(self, bound: float) -> float:
        """The factor on the accelerations (speed scale squared) that brings every element within
        ``bound``: the dynamic part (moving - static: accelerations and velocity products) scales
        with the square of a uniform slow-down, element by element."""
        over = np.abs(self.moving) > bound
        if not over.any():
            return 1.0
        m, g = self.moving[over], self.static[over]
        return float(np.clip(((bound * np.sign(m) - g) / (m - g)).min(), 1e-3, 1.0))


def torque_demand(traj: TimedTrajectory, torques_at: TorquesAt, torque_limits: np.ndarray,
                  stride: int = ARM_STRIDE) -> TorqueDemand:
    """The :class:`TorqueDemand` of a trajectory, every ``stride`` samples and at its end."""
    lim = np.asarray(torque_limits, dtype=float)
    if lim.shape != (traj.q.shape[1],) or not np.all(lim > 0):
        raise ValueError(f"torque limits {torque_limits}: need one positive value per joint")
    idx = np.unique(np.r_[np.arange(0, traj.samples, stride), traj.samples - 1])
    zero = np.zeros(traj.q.shape[1])
    moving = np.array([torques_at(traj.q[k], traj.dq[k], traj.ddq[k]) / lim for k in idx])
    static = np.array([torques_at(traj.q[k], zero, zero) / lim for k in idx])
    return TorqueDemand(moving, static)


def arm_carry_timing(path: np.ndarray, limits: JointLimits, carry: CarryLimit, poses_at: PosesAt,
                     dt: float = DT, torques_at: TorquesAt | None = None,
                     torque_limits: np.ndarray | None = None) -> tuple[TimedTrajectory, JointLimits]:
    """Stop-at-waypoint arm timing slowed in time until the riders' friction demand
    (:func:`held_object_demand`) is within ``carry`` and, with ``torques_at`` (the arm's inverse
    dynamics with the stack in the hand), every joint torque within :data:`TORQUE_SAFETY` of
    ``torque_limits``; and the slowed limits. Raises RiderSlipError when the held stack tilts so far
    along the path that no timing keeps the riders, TorqueLimitError when the arm cannot even hold it
    still somewhere on the path (the path itself must change)."""
    if (torques_at is None) != (torque_limits is None):
        raise ValueError("torques_at and torque_limits go together")
    scale = 1.0
    for _ in range(2 * RESCALE_ROUNDS + 1):
        used = limits if scale == 1.0 else limits.scaled(scale)
        traj = time_stop_at_waypoints(path, used, dt)
        peak, static = held_object_demand(traj, poses_at)
        if static > allowed_tilt_sine(carry) * G:
            raise RiderSlipError(f"the held object tilts {np.degrees(np.arcsin(min(1.0, static / G))):.1f} deg "
                                 f"on the way: its riders would slide")
        torque = None if torques_at is None else torque_demand(traj, torques_at, torque_limits)
        if torque is not None and torque.hold > TORQUE_SAFETY:
            raise TorqueLimitError(f"holding the stack needs {torque.hold:.0%} of joint {torque.hold_joint}'s "
                                   f"torque (at most {TORQUE_SAFETY:.0%})")
        if peak <= carry.max_acceleration and (torque is None or torque.peak <= TORQUE_SAFETY):
            note = (f"carry: riders' demand {peak:.2f} m/s^2 (limit {carry.max_acceleration:.2f})"
                    + (f", torque {torque.peak:.0%} of the limit" if torque is not None else "")
                    + f", speed scale {scale:.3f}")
            return TimedTrajectory(traj.q, traj.dq, traj.ddq, traj.dt, traj.timing,
                                   "; ".join(x for x in (traj.note, note) if x), traj.waypoints, traj.requested), used
        factor = 0.95
        if peak > carry.max_acceleration:
            factor = min(factor, float(np.sqrt(max(1e-3, carry.max_acceleration - static) / max(1e-9, peak - static))))
        if torque is not None:
            factor = min(factor, 0.995 * float(np.sqrt(torque.speed_squared(TORQUE_SAFETY))))
        scale *= factor
    raise RiderSlipError(f"no arm timing keeps the riders within {carry.max_acceleration:.2f} m/s^2"
                         + (f" and the torques within {TORQUE_SAFETY:.0%}" if torques_at is not None else ""))
