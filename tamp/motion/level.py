"""Arm paths that keep a held stack level, so friction-held riders do not slide off on the way.

A rider slides when its support tilts so far that the downhill pull ``g sin(tilt)`` alone uses
up its friction (tamp.motion.carry_limits.arm_carry_timing refuses such a path: no timing slows
gravity). A collision-free joint path between two level configurations need not stay level: the
sampling planner's detours tilted trays by 5-53 deg and straight lines between IK solutions in
different wrist branches by 31-47 deg (generated scene n12 H4 seed 10662: 162 transfers refused
after planning, 59 s of a 141 s run). :func:`level_path` projects such a path, densely, back onto
level configurations (least-norm joint steps on the tilt, which move the tool a little: 23 mm
on a test's line), checks the result with the path's own validity check and keeps few waypoints
whose straight segments stay level and free.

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
    PlanStats,
    first_invalid_on_path,
    reduce_waypoints,
    segment_states,
)

PROJECT_TO = 0.3  # share of the allowed tilt (sine) a projected state is brought within
SEGMENT_TO = 0.8  # share a kept straight segment may reach between its checked states
ITERATIONS = 20  # Newton steps of one projection
MAX_STEP = 0.2  # rad: the longest joint step of one (a linear step across a large tilt overshoots)
DAMPING = 1e-4  # of the normal equations (rad^2): steps stay bounded near a singular wrist
MAX_JUMP = 3.0  # largest joint-space step between neighbouring projected states, in resolutions
RESOLUTION = 0.02  # rad between checked states: the arm motions' (tamp.motion.pipeline's default)
WALK_ROUNDS = 3  # walks of :func:`level_walk`, each from where the last ended
BRANCH_GAP = 0.5  # rad: a level walk along the straight line that ends farther off did not reach the goal


class TiltError(NoPathError):
    """The path cannot be kept level (a projection fails, jumps, leaves the joint limits or collides)."""

    reason = "cannot keep level"


@dataclass(frozen=True, eq=False)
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


def tilt_sines(z: np.ndarray) -> np.ndarray:
    """The sine of the tilt of unit axes ``z`` (rows, world-aligned) from the vertical; 1 for an
    axis at or below the horizontal (it tilts 90 deg or more)."""
    z = np.asarray(z, dtype=float)
    return np.where(z[..., 2] > 0.0, np.hypot(z[..., 0], z[..., 1]), 1.0)


def _axes(rots, hold: LevelHold) -> np.ndarray:
    return hold.axes @ np.asarray(rots[7], dtype=float).reshape(3, 3).T  # (k, 3), world-aligned


def tilt_sine(q: np.ndarray, hold: LevelHold) -> float:
    """The largest tilt sine of ``hold``'s axes at arm joints ``q``."""
    return float(tilt_sines(_axes(chain(q)[0], hold)).max())


def levelled(q: np.ndarray, hold: LevelHold, bounds: tuple[np.ndarray, np.ndarray],
             target: float | None = None) -> np.ndarray | None:
    """``q`` (clipped into ``bounds``) moved least, by damped least squares on the horizontal parts
    of all of ``hold``'s axes, until each one's tilt sine is within ``target`` (default
    :data:`PROJECT_TO` of the allowed), inside ``bounds``; None if the Newton steps do not get there."""
    goal = PROJECT_TO * hold.max_sin if target is None else target
    low, high = bounds
    q = np.clip(np.asarray(q, dtype=float), low, high)
    for _ in range(ITERATIONS):
        rots, origins = chain(q)
        z = _axes(rots, hold)
        s = tilt_sines(z)
        if s.max() <= goal:
            return q
        if np.any(z[:, 2] <= 0.0):
            return None
        ang = np.asarray(jacobian_rows(rots, origins)[3:], dtype=float)  # 3x7: omega per joint rate
        rows = np.vstack([np.cross(-zi, ang.T).T[:2] for zi in z])  # d(z_xy)/dq = (omega x z)_xy, (2k, 7)
        shrink = np.where(s > 0.5 * goal, 1.0 - 0.5 * goal / np.maximum(s, 1e-12), 0.0)
        rhs = (-z[:, :2] * shrink[:, None]).ravel()  # each axis's horizontal part towards half the goal
        step = _bounded_step(rows, rhs, q, low, high)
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


def _line_sines(a: np.ndarray, b: np.ndarray, hold: LevelHold, resolution: float) -> np.ndarray:
    return np.array([tilt_sine(q, hold) for q in segment_states(a, b, resolution)])


def _path_tilt(waypoints: np.ndarray, hold: LevelHold, resolution: float) -> float:
    return max(float(_line_sines(a, b, hold, resolution).max()) for a, b in zip(waypoints[:-1], waypoints[1:], strict=True))


def level_walk(start: np.ndarray, goal: np.ndarray, hold: LevelHold, bounds: tuple[np.ndarray, np.ndarray],
               resolution: float = RESOLUTION) -> np.ndarray | None:
    """Where a walk from ``start`` ends that takes the straight line's steps towards ``goal``, each
    projected level from the last (:func:`levelled`), walking again from where it ends up to
    :data:`WALK_ROUNDS` times (the projections drift it off the line): ``goal`` itself when a line
    stays level, None when the walk cannot stay level."""
    p, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    for _ in range(WALK_ROUNDS):
        line = segment_states(p, b, resolution)
        if max(tilt_sine(q, hold) for q in line) <= SEGMENT_TO * hold.max_sin:
            return b
        for prev, q in zip(line[:-1], line[1:], strict=True):
            p = levelled(p + (q - prev), hold, bounds)
            if p is None:
                return None
    return p


def branch_gap(start: np.ndarray, goal: np.ndarray, hold: LevelHold, bounds: tuple[np.ndarray, np.ndarray],
               resolution: float = RESOLUTION) -> float:
    """How far (joint-space L2) from ``goal`` the :func:`level_walk` from ``start`` ends (inf when
    it cannot stay level). Small between IK solutions in one wrist branch (0.00-0.07 rad on a
    box's transfers, generated scene n12 H4 seed 10662); large where the goal's solution is in
    another branch (1.9-4.0 rad on 27 of its transfers, none of whose sampled paths could be
    levelled). Not a proof: some pairs with a large gap are joined level by another path."""
    end = level_walk(start, goal, hold, bounds, resolution)
    return float("inf") if end is None else float(np.linalg.norm(end - np.asarray(goal, dtype=float)))


def level_path(path: PlannedPath, hold: LevelHold, is_valid: IsValid, bounds: tuple[np.ndarray, np.ndarray],
               resolution: float) -> PlannedPath:
    """``path`` itself when it stays within :data:`SEGMENT_TO` of the allowed tilt; else its dense
    states projected onto level ones (:func:`levelled`), checked with ``is_valid`` and reduced to
    few straight segments that stay level and free. Where that fails, ``path`` itself if it stays
    within the allowed tilt (the rider timing accepts it). Raises TiltError."""
    wp = np.asarray(path.waypoints, dtype=float)
    tilt = _path_tilt(wp, hold, resolution)
    if tilt <= SEGMENT_TO * hold.max_sin:
        return path
    try:
        pts = _projected(wp, hold, is_valid, bounds, resolution)
    except TiltError:
        if tilt <= hold.max_sin:
            return path
        raise
    st = path.stats
    keep = _reduce(pts, hold, is_valid, resolution)
    return PlannedPath(pts[keep], PlanStats(f"{st.planner}+level", False, st.solve_s, st.simplify_s,
                                            st.attempts, st.checks, st.goal_index))


def _projected(wp: np.ndarray, hold: LevelHold, is_valid: IsValid, bounds: tuple[np.ndarray, np.ndarray],
               resolution: float) -> np.ndarray:
    """The path's dense states projected level between its own two ends, every neighbouring pair
    level and the whole free; raises TiltError."""
    low, high = (np.asarray(b, dtype=float) for b in bounds)
    parts = [segment_states(a, b, resolution)[:-1] for a, b in zip(wp[:-1], wp[1:], strict=True)]
    dense = np.vstack([*parts, wp[-1:]])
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
        if _line_sines(pts[k], pts[k + 1], hold, resolution).max() > SEGMENT_TO * hold.max_sin:
            raise TiltError(f"the levelled path tilts between states {k} and {k + 1} of {len(pts)}")
    if first_invalid_on_path(pts, is_valid, resolution) is not None:
        raise TiltError("the levelled path collides")
    return pts


def _reduce(pts: np.ndarray, hold: LevelHold, is_valid: IsValid, resolution: float) -> list[int]:
    """Indices of the projected states to keep: a chord is kept when it stays level (checked
    first, it is cheap) and free; else it is split at its most tilted state (at its middle when
    only a collision refuses it)."""
    bound = SEGMENT_TO * hold.max_sin

    def segment_ok(a: int, b: int) -> tuple[bool, int]:
        u = np.linspace(0.0, 1.0, b - a + 1)[1:-1, None]
        sines = [tilt_sine(q, hold) for q in (1.0 - u) * pts[a] + u * pts[b]]
        if max(sines) > bound or _line_sines(pts[a], pts[b], hold, resolution).max() > bound:
            return False, a + 1 + int(np.argmax(sines))
        return first_invalid_on_path(pts[[a, b]], is_valid, resolution) is None, (a + b) // 2

    return reduce_waypoints(len(pts), segment_ok)


def across_branches(start: np.ndarray, goal: np.ndarray, hold: LevelHold, is_valid: IsValid,
                    bounds: tuple[np.ndarray, np.ndarray], resolution: float) -> PlannedPath:
    """The two straight segments through one levelled midpoint, when both stay level and free, for
    a pair whose :func:`branch_gap` is large, instead of a sampled path: on the 27 such box
    transfers of generated scene n12 H4 seed 10662 none of the sampled paths could be levelled
    (0.06-1.0 s each), and no path through one of 200 random level midpoints was level. Some
    random level pairs with a large gap are joined so. Raises TiltError."""
    a, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    mid = levelled(0.5 * (a + b), hold, bounds)
    wp = None if mid is None else np.array([a, mid, b])
    if wp is None or _path_tilt(wp, hold, resolution) > SEGMENT_TO * hold.max_sin:
        raise TiltError("the goal is level only in another wrist branch: a level walk along the straight line "
                        "ends far from it, and the path through a level midpoint tilts")
    if first_invalid_on_path(wp, is_valid, resolution) is not None:
        raise TiltError("the goal is level only in another wrist branch: the path through a level midpoint collides")
    return PlannedPath(wp, PlanStats("level midpoint", False))
