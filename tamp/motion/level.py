"""Arm paths that keep a held stack level, so friction-held riders do not slide off on the way.

A rider slides when its support tilts so far that the downhill pull ``g sin(tilt)`` alone uses
up its friction (tamp.motion.carry_limits.arm_carry_timing refuses such a path: no timing slows
gravity). A collision-free joint path between two level configurations need not stay level: the
sampling planner's detours tilted trays by 5-53 deg and straight lines across a wrist flip by
31-40 deg (generated scene n12 H4 seed 10662: 162 transfers refused after planning, 59 s of a
141 s run). :func:`level_path` projects such a path, densely, back onto level configurations
(least-norm joint steps on the tilt, the other four degrees of freedom left as planned), checks
the result with the path's own validity check and keeps the fewest waypoints whose straight
segments stay level and free.

The tilt is the angle between an object's z axis and the vertical; the base only yaws, so the
arm's link0 frame gives it. Pure math on :func:`robots.kinematics.chain`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.kinematics import chain, jacobian_rows
from tamp.motion.planning import (
    IsValid,
    NoPathError,
    PlannedPath,
    first_invalid_on_path,
    segment_states,
)

PROJECT_TO = 0.3  # share of the allowed tilt (sine) a projected state is brought within
SEGMENT_TO = 0.8  # share a kept straight segment may reach between its checked states
ITERATIONS = 20  # Newton steps of one projection
MAX_STEP = 0.2  # rad: the longest joint step of one (a linear step across a large tilt overshoots)
DAMPING = 1e-4  # of the 2x2 normal equations (rad^2): steps stay bounded near a singular wrist
MAX_JUMP = 3.0  # largest joint-space step between neighbouring projected states, in resolutions
RESOLUTION = 0.02  # rad between checked states: the arm motions' (tamp.motion.pipeline's default)
WALK_ROUNDS = 3  # walks of :func:`level_walk`, each from where the last ended
BRANCH_GAP = 0.5  # rad: a level walk along the straight line ending farther from the goal is in another branch


class TiltError(NoPathError):
    """The path cannot be kept level (a projection fails, jumps, leaves the joint limits or collides)."""

    reason = "cannot keep level"


@dataclass(frozen=True)
class LevelHold:
    """What must stay level: the z axes (rows, TCP frame) of the held object and its riders, and
    the sine of the tilt they may reach."""

    axes: np.ndarray
    max_sin: float

    def __post_init__(self) -> None:
        axes = np.asarray(self.axes, dtype=float).reshape(-1, 3)
        if not (0.0 < self.max_sin < 1.0):
            raise ValueError(f"allowed tilt sine {self.max_sin}: must be in (0, 1)")
        if len(axes) == 0 or not np.allclose(np.linalg.norm(axes, axis=1), 1.0, atol=1e-6):
            raise ValueError("level hold: need at least one unit axis")
        object.__setattr__(self, "axes", axes)


def _tcp_rotation(rots) -> np.ndarray:
    return np.asarray(rots[7], dtype=float).reshape(3, 3)


def _sine(rots, hold: LevelHold) -> float:
    z = hold.axes @ _tcp_rotation(rots).T  # (k, 3), world-aligned
    return float(np.where(z[:, 2] > 0.0, np.hypot(z[:, 0], z[:, 1]), 1.0).max())


def tilt_sine(q: np.ndarray, hold: LevelHold) -> float:
    """The largest sine of tilt of ``hold``'s axes at arm joints ``q`` (1 for an axis pointing down)."""
    return _sine(chain(q)[0], hold)


def levelled(q: np.ndarray, hold: LevelHold, bounds: tuple[np.ndarray, np.ndarray],
             target: float | None = None) -> np.ndarray | None:
    """``q`` moved least (damped least squares on the first axis's horizontal part) until every
    axis's tilt sine is within ``target`` (default :data:`PROJECT_TO` of the allowed), inside
    ``bounds``; None if the Newton steps do not get there."""
    goal = PROJECT_TO * hold.max_sin if target is None else target
    low, high = bounds
    q = np.asarray(q, dtype=float).copy()
    a = hold.axes[0]
    for _ in range(ITERATIONS):
        rots, origins = chain(q)
        if _sine(rots, hold) <= goal:
            return q
        z = _tcp_rotation(rots) @ a
        if z[2] <= 0.0:
            return None
        ang = np.asarray(jacobian_rows(rots, origins)[3:], dtype=float)  # 3x7: d(omega)/dq
        dz = np.cross(-z, ang.T).T  # dz/dq = omega x z = -z x omega, (3, 7)
        rhs = -z[:2] * (1.0 - 0.5 * goal / max(1e-12, float(np.hypot(z[0], z[1]))))
        step = _bounded_step(dz[:2], rhs, q, low, high)
        if step is None:
            return None
        q = np.clip(q + step, low, high)
    return q if tilt_sine(q, hold) <= goal else None


def _bounded_step(rows: np.ndarray, rhs: np.ndarray, q: np.ndarray, low: np.ndarray,
                  high: np.ndarray) -> np.ndarray | None:
    """The damped least-norm joint step with ``rows @ step ~ rhs``, at most :data:`MAX_STEP` long,
    that moves no joint beyond its limit: a joint that would leave is held and the step solved
    again without it (the other joints take over the tilt it was to correct); None if all are held."""
    free = np.ones(len(q), dtype=bool)
    while free.any():
        a = rows * free
        step = a.T @ np.linalg.solve(a @ a.T + DAMPING * np.eye(len(rhs)), rhs)
        step *= min(1.0, MAX_STEP / max(1e-12, float(np.linalg.norm(step))))
        out = free & ((q + step > high) | (q + step < low))
        if not out.any():
            return step
        free &= ~out
    return None


def _dense(waypoints: np.ndarray, resolution: float) -> np.ndarray:
    parts = [segment_states(a, b, resolution)[:-1] for a, b in zip(waypoints[:-1], waypoints[1:], strict=True)]
    return np.vstack([*parts, waypoints[-1:]])


def _segment_level(a: np.ndarray, b: np.ndarray, hold: LevelHold, resolution: float) -> bool:
    bound = SEGMENT_TO * hold.max_sin
    return all(tilt_sine(q, hold) <= bound for q in segment_states(a, b, resolution))


def level_walk(start: np.ndarray, goal: np.ndarray, hold: LevelHold, bounds: tuple[np.ndarray, np.ndarray],
               resolution: float = RESOLUTION) -> np.ndarray | None:
    """Where a walk from ``start`` ends that takes the straight line's steps towards ``goal``, each
    projected level from the last (:func:`levelled`), walking again from where it ends up to
    :data:`WALK_ROUNDS` times (the projections drift it off the line): ``goal`` itself when a line
    stays level, None when the walk cannot stay level. It stays in ``start``'s wrist branch."""
    p, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    for _ in range(WALK_ROUNDS):
        line = segment_states(p, b, resolution)
        if all(tilt_sine(q, hold) <= SEGMENT_TO * hold.max_sin for q in line):
            return b
        for prev, q in zip(line[:-1], line[1:], strict=True):
            p = levelled(p + (q - prev), hold, bounds)
            if p is None:
                return None
    return p


def branch_gap(start: np.ndarray, goal: np.ndarray, hold: LevelHold, bounds: tuple[np.ndarray, np.ndarray],
               resolution: float = RESOLUTION) -> float:
    """How far (joint-space L2) from ``goal`` the :func:`level_walk` from ``start`` ends (inf when
    it cannot stay level). A large gap means the two are level in different wrist branches (the
    joint limits keep the Panda's wrist from flipping while level): every planned path between them
    was refused (generated scene n12 H4 seed 10662: 27 of 27 box transfers, their straight lines
    tilting 31-47 deg, ended 1.9-4.0 rad off)."""
    end = level_walk(start, goal, hold, bounds, resolution)
    return float("inf") if end is None else float(np.linalg.norm(end - np.asarray(goal, dtype=float)))


def level_path(path: PlannedPath, hold: LevelHold, is_valid: IsValid, bounds: tuple[np.ndarray, np.ndarray],
               resolution: float) -> PlannedPath:
    """``path`` itself when it stays level; else its dense states projected onto level ones
    (:func:`levelled`), checked with ``is_valid`` and reduced to the fewest straight segments
    that stay level and free (Douglas-Peucker on the projected states). Raises TiltError."""
    wp = np.asarray(path.waypoints, dtype=float)
    if all(_segment_level(a, b, hold, resolution) for a, b in zip(wp[:-1], wp[1:], strict=True)):
        return path
    low, high = (np.asarray(b, dtype=float) for b in bounds)
    dense = _dense(wp, resolution)
    projected = []
    for k, q in enumerate(dense):
        p = levelled(q, hold, (low, high))
        if p is None:
            raise TiltError(f"no level configuration near state {k} of {len(dense)} of the path")
        if projected and float(np.linalg.norm(p - projected[-1])) > MAX_JUMP * resolution:
            raise TiltError(f"the level configurations jump at state {k} of {len(dense)}")
        projected.append(p)
    projected[0], projected[-1] = wp[0], wp[-1]  # the path's own ends
    pts = np.array(projected)
    for k in range(len(pts) - 1):
        if not _segment_level(pts[k], pts[k + 1], hold, resolution):
            raise TiltError(f"the levelled path tilts between states {k} and {k + 1} of {len(pts)}")
    bad = first_invalid_on_path(pts, is_valid, resolution)
    if bad is not None:
        raise TiltError("the levelled path collides")
    keep = _reduce(pts, hold, is_valid, resolution)
    return PlannedPath(pts[keep], path.stats)


def _reduce(pts: np.ndarray, hold: LevelHold, is_valid: IsValid, resolution: float) -> list[int]:
    """Indices of the projected states to keep: a segment is kept whole when it stays level
    (checked first, it is cheap) and free; else it is split at its most tilted state."""
    keep, stack = {0, len(pts) - 1}, [(0, len(pts) - 1)]
    while stack:
        a, b = stack.pop()
        if b - a <= 1:
            continue
        if _segment_level(pts[a], pts[b], hold, resolution) and \
                first_invalid_on_path(pts[[a, b]], is_valid, resolution) is None:
            continue
        mid = (a + b) // 2
        keep.add(mid)
        stack += [(a, mid), (mid, b)]
    return sorted(keep)
