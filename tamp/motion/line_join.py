"""A joint motion joined with the Cartesian lines before and after it, without stopping between them.

A stack action lifts the grasped object along a line (tamp.motion.line_timing), stops, moves it
above its place pose (a joint motion), stops, and lowers it along a line; each stop costs a braking
and an accelerating phase. Here the lines and the joint motion run as one: a line before it leaves
its end moving at an exit speed, the joint motion starts with that velocity and acceleration and
arrives where the line after it starts already moving down that line (its waypoints blended in
between as :func:`tamp.motion.timing.time_blended` blends them), and each line is the same smooth
curve through its dense IK points as :func:`tamp.motion.line_timing.time_along_line` runs, with a
profile of its arc-length share that starts or ends at that speed. The lines stay on the line
exactly as the line timing's do; only the joint motion leaves its planned segments (it bends out
of and into the lines), so it is checked again as a whole with its own checker.

Speeds at the joins are tried as shares of the fastest each line allows (:data:`ENTRY_SHARES`), at
the line timing's acceleration shares that keep a reserve for the curves' bends; the fastest
candidate that keeps every limit, stays on the lines, is collision-free and beats the motions
timed apart is kept. Otherwise there is no joined motion and they run as they were.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ruckig import RuckigError

from robots.limits import JointLimits
from tamp.motion.limit_check import first_violation
from tamp.motion.line_timing import (
    SHARES,
    OnLine,
    along_curve,
    first_collision_off_the_points,
    first_off_line,
    fit_line,
    poly,
    u_limits,
)
from tamp.motion.timing import (
    IsValid,
    as_path,
    blended_samples,
    blended_segments,
    first_invalid_sample,
    sample_count,
    unit_samples,
    unit_trajectory,
    via_velocities,
)
from tamp.motion.trajectory import BLENDED, DT, TimedTrajectory

ENTRY_SHARES = (0.8, 0.6, 0.4, 0.2)  # of a line's fastest arc-length speed, the speeds at its join
ACCELERATION_SHARES = SHARES[1:]  # of the lines' acceleration and jerk limits (the rest for the curves' bends)
NONE_TIMED = "ruckig times no speed at the joins"
OVERSHOOT = 1e-9  # of a line: how far its profile may pass an end (a profile that runs back is refused)


class _Overshoot(Exception):
    """A line's profile would pass the line's end and come back."""


@dataclass(frozen=True, eq=False)
class LinePart:
    """A Cartesian line to join: its dense IK points, its reduced waypoints, whether the tool at a
    configuration is on it, and the checker it was planned with."""

    dense: np.ndarray
    waypoints: np.ndarray
    on_line: OnLine
    is_valid: IsValid


@dataclass(frozen=True, eq=False)
class _Candidate:
    """One way to time the joined motion, solved but not sampled: its duration, each line's
    profile (``(profile, speed of u at its start, at its end)`` or None) and the joint part's segments."""

    duration: float
    lines: tuple
    segments: list
    vias: np.ndarray
    accs: np.ndarray


def _candidates(lines, joint: np.ndarray, limits: JointLimits, dt: float) -> list[_Candidate]:
    """Every candidate ruckig can time, fastest first; ``lines``: (dense points, fitted curve) of
    the line before and after, or (None, None)."""
    out = []
    for share in ACCELERATION_SHARES:
        bounds = [None if coef is None else u_limits(coef, limits, share) for _, coef in lines]
        for entry in ENTRY_SHARES:
            vias, accs = via_velocities(joint, limits), np.zeros_like(joint)
            profiles = []
            try:
                for k, ((_, coef), lim) in enumerate(zip(lines, bounds, strict=True)):
                    if coef is None:
                        profiles.append(None)
                        continue
                    leaving = k == 0  # the line before leaves its end at du, the one after starts at it
                    du = entry * lim[0]
                    v0, v1 = (0.0, du) if leaving else (du, 0.0)
                    prof = unit_trajectory(*lim, dt, v0=v0, v1=v1)
                    ext = prof.position_extrema[0]
                    if ext.min < -OVERSHOOT or ext.max > 1.0 + OVERSHOOT:
                        raise _Overshoot  # the speed cannot be reached (or braked) on the line: it would run back
                    u, ours = (1.0, 0) if leaving else (0.0, -1)  # the joint motion starts / ends in the line's state
                    vias[ours] = poly(coef, np.array([u]), 1)[0] * du
                    accs[ours] = poly(coef, np.array([u]), 2)[0] * du * du
                    profiles.append((prof, v0, v1))
                segments, _ = blended_segments(joint, vias, limits, dt, accs)
            except (RuntimeError, RuckigError, _Overshoot):
                continue
            if segments is None:
                continue
            steps = sum(sample_count(p[0], dt) for p in profiles if p is not None) + sum(sample_count(t, dt) for t in segments)
            out.append(_Candidate(steps * dt, tuple(profiles), segments, vias, accs))
    return sorted(out, key=lambda c: c.duration)


def _sampled(c: _Candidate, lines, joint: np.ndarray, limits: JointLimits, dt: float):
    """(q, dq, ddq) of candidate ``c`` and the (first, last) sample of its joint part."""
    parts = []
    for (pts, coef), p in zip(lines, c.lines, strict=True):
        if p is None:
            parts.append(None)
            continue
        prof, v0, v1 = p
        parts.append(along_curve(coef, np.vstack([[0.0, v0, 0.0], unit_samples(prof, v1, dt)]), pts))
    mid, _ = blended_samples(joint, c.vias, limits, dt, c.accs, c.segments)
    before, after = parts
    pieces = [x for x in (before, mid, after) if x is not None]
    joined = tuple(np.concatenate([pieces[0][i], *(x[i][1:] for x in pieces[1:])]) for i in range(3))
    first = 0 if before is None else len(before[0]) - 1
    return joined, (first, first + len(mid[0]) - 1)


def _off_line(line: LinePart | None, q: np.ndarray) -> int | None:
    """The first checked sample of ``q`` (a line's part) off the line, or None."""
    return None if line is None else first_off_line(q, line.on_line)


def _line_collides(line: LinePart | None, q: np.ndarray, pts, resolution: float) -> int | None:
    """The first invalid sample of a line's part, checked only where it strays from the checked dense points."""
    return None if line is None else first_collision_off_the_points(q, pts, line.is_valid, resolution)


def time_joined(head: LinePart | None, joint: np.ndarray, joint_valid: IsValid, tail: LinePart | None,
                limits: JointLimits, beat: float, resolution: float = 0.02,
                dt: float = DT) -> tuple[TimedTrajectory | None, str]:
    """The line ``head`` (or none), the joint path ``joint`` (waypoints, planned with
    ``joint_valid``) and the line ``tail`` (or none) run as one motion without stops (module
    docstring), or None and why not; ``beat``: their duration timed apart, which it must beat."""
    mid = as_path(joint, limits)
    if head is None and tail is None:
        return None, "no line to join"
    pts = [None if p is None else as_path(p.dense, limits) for p in (head, tail)]
    if len(mid) < 2 or any(p is not None and len(p) < 2 for p in pts) \
            or (head is not None and np.abs(pts[0][-1] - mid[0]).max() > 1e-9) \
            or (tail is not None and np.abs(mid[-1] - pts[1][0]).max() > 1e-9):
        return None, "the motions do not meet"
    lines = [(p, None if p is None else fit_line(p)) for p in pts]
    reason = NONE_TIMED
    for c in _candidates(lines, mid, limits, dt):
        if c.duration >= beat - dt / 2:  # the rest are slower still
            slower = f"joined is not faster ({c.duration:.3f} s vs {beat:.3f} s)"
            reason = slower if reason == NONE_TIMED else f"{reason}; the rest are not faster"
            break
        (q, dq, ddq), (a, b) = _sampled(c, lines, mid, limits, dt)
        if (bad := first_violation(q, dq, ddq, limits, dt)) is not None:
            reason = f"joined breaks a limit: {bad.message(dt)}"
            continue
        if _off_line(head, q[:a + 1]) is not None or _off_line(tail, q[b:]) is not None:
            reason = "joined leaves a line"
            continue
        if (k := first_invalid_sample(q[a:b + 1], joint_valid, resolution)) is not None:
            reason = f"joined collides between the lines at t={(a + k) * dt:.3f} s"
            continue
        if _line_collides(head, q[:a + 1], pts[0], resolution) is not None \
                or _line_collides(tail, q[b:], pts[1], resolution) is not None:
            reason = "joined collides on a line"
            continue
        wps = [as_path(p.waypoints, limits) for p in (head, tail) if p is not None]
        waypoints = np.vstack([*([wps[0]] if head is not None else []), mid[1 if head is not None else 0:],
                               *([wps[-1][1:]] if tail is not None else [])])
        return TimedTrajectory(q, dq, ddq, dt, BLENDED, "", waypoints, BLENDED), ""
    return None, reason
