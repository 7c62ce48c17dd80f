"""One arm or base motion end to end: plan (OMPL or Cartesian), then time it (blended, along a line, or stop), with costs.

This is the entry point the executor calls per motion segment; each step's wall time is kept
so benchmarks can split planning into solve / simplify / timing. Planning and the blend's
re-check move the robot through the states they test; when ``is_valid`` is a checker that moves
a robot (it has ``current_state()`` and ``set_state(q)``, as CollisionChecker does) the robot is put back where it was before the call returns or raises.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from robots.limits import JointLimits
from tamp.motion.carry_limits import CarryLimit, carry_timing
from tamp.motion.cartesian import ForwardKinematics, InverseKinematics, cartesian_path, line_check
from tamp.motion.level import BRANCH_GAP, LevelHold, across_branches, branch_gap, level_path
from tamp.motion.line_join import LinePart, time_joined
from tamp.motion.line_timing import OnLine, time_along_line
from tamp.motion.planning import IsValid, PlannedPath, Routes, plan_base_path, plan_joint_path
from tamp.motion.timing import time_blended_or_stop, time_stop_at_waypoints
from tamp.motion.trajectory import TimedTrajectory


@runtime_checkable
class MovesRobot(Protocol):
    """A validity checker that moves a robot to the states it checks (and can put it back)."""

    def current_state(self) -> np.ndarray: ...

    def set_state(self, q: np.ndarray) -> None: ...


@dataclass(frozen=True, eq=False)
class TimedMotion:
    """A planned, timed motion: its path, its 1 kHz trajectory, and what each stage cost (s)."""

    kind: str
    path: PlannedPath
    trajectory: TimedTrajectory
    plan_s: float
    timing_s: float
    limits: JointLimits | None = None  # the slowed limits it was timed within, when not the robot's

    @property
    def solve_s(self) -> float:
        return self.path.stats.solve_s

    @property
    def simplify_s(self) -> float:
        return self.path.stats.simplify_s


def _planned_and_timed(kind: str, plan: Callable[[], PlannedPath], limits: JointLimits, is_valid: IsValid,
                       blended: bool, resolution: float, carry: CarryLimit | None = None,
                       timing: Callable[[PlannedPath], TimedTrajectory] | None = None) -> TimedMotion:
    """Run ``plan``, time its path (blended with a re-check, or stopping at waypoints; within a
    carried stack's acceleration limit when ``carry`` is given; with ``timing`` when given), keep
    both costs."""
    saved = is_valid.current_state() if isinstance(is_valid, MovesRobot) else None
    try:
        t0 = time.perf_counter()
        path = plan()
        t1 = time.perf_counter()
        used = None
        if timing is not None:
            traj = timing(path)
        elif carry is not None:
            traj, used = carry_timing(path.waypoints, limits, carry, is_valid=is_valid, resolution=resolution)
        elif blended:
            traj = time_blended_or_stop(path.waypoints, limits, is_valid, resolution)
        else:
            traj = time_stop_at_waypoints(path.waypoints, limits)
        return TimedMotion(kind, path, traj, t1 - t0, time.perf_counter() - t1, used)
    finally:
        if saved is not None:
            is_valid.set_state(saved)


def plan_timed_joint_motion(
    start: np.ndarray,
    goal: np.ndarray,
    is_valid: IsValid,
    limits: JointLimits,
    kind: str = "transit",
    planner: str = "RRTConnect",
    time_limit: float = 1.0,
    resolution: float = 0.02,
    blended: bool = True,
    attempts: int = 3,
    level: LevelHold | None = None,
) -> TimedMotion:
    """Plan a joint-space motion inside ``limits``' bounds and time it (blended by default);
    with ``level`` (a held stack with riders) the path is kept level (tamp.motion.level) and timed
    stopping at its waypoints (a blend would cut its corners)."""
    bounds = (limits.position_min, limits.position_max)

    def plan() -> PlannedPath:
        if level is not None and is_valid(start) and is_valid(goal) \
                and branch_gap(start, goal, level, bounds, resolution) > BRANCH_GAP:
            return across_branches(start, goal, level, is_valid, bounds, resolution)  # no sampling
        path = plan_joint_path(start, goal, is_valid, bounds, planner=planner, time_limit=time_limit,
                               resolution=resolution, attempts=attempts)
        return path if level is None else level_path(path, level, is_valid, bounds, resolution)

    return _planned_and_timed(kind, plan, limits, is_valid, blended and level is None, resolution)


def plan_timed_cartesian_motion(
    q_start: np.ndarray,
    target: np.ndarray,
    fk: ForwardKinematics,
    ik: InverseKinematics,
    is_valid: IsValid,
    limits: JointLimits,
    kind: str = "approach",
    resolution: float = 0.02,
    tolerance: float = 0.002,
) -> TimedMotion:
    """A straight-line tool motion, timed through its dense IK points without stopping where the
    tool then stays on the line, else stopping at its (few) waypoints (tamp.motion.line_timing)."""
    bounds = (limits.position_min, limits.position_max)
    on_line = line_checker(q_start, target, fk, tolerance)

    def timing(path: PlannedPath) -> TimedTrajectory:
        return time_along_line(path.dense, path.waypoints, limits, on_line, is_valid, resolution)

    return _planned_and_timed(
        kind, lambda: cartesian_path(q_start, target, fk, ik, is_valid, bounds, tolerance=tolerance,
                                     resolution=resolution),
        limits, is_valid, False, resolution, timing=timing)


def join_lines(head: TimedMotion | None, head_line: OnLine | None, head_valid: IsValid | None,
               joint: TimedMotion, joint_valid: IsValid,
               tail: TimedMotion | None, tail_line: OnLine | None, tail_valid: IsValid | None,
               limits: JointLimits, kind: str, resolution: float = 0.02) -> TimedMotion | None:
    """The Cartesian line ``head`` (or None), the joint motion ``joint`` and the line ``tail`` (or
    None), each planned and timed with its checker, as one motion without stops
    (tamp.motion.line_join), or None where that is not kept. ``head_line`` / ``tail_line``: whether
    the tool at q is on that line. Checkers that move the robot are put back."""
    parts = [None if m is None else LinePart(m.path.dense, m.path.waypoints, on, valid)
             for m, on, valid in ((head, head_line, head_valid), (tail, tail_line, tail_valid))]
    motions = [m for m in (head, joint, tail) if m is not None]
    checkers = [v for v in (head_valid, joint_valid, tail_valid) if v is not None]
    saved = [v.current_state() if isinstance(v, MovesRobot) else None for v in checkers]
    try:
        t0 = time.perf_counter()
        joined, _ = time_joined(parts[0], joint.path.waypoints, joint_valid, parts[1], limits,
                                sum(m.trajectory.duration for m in motions), resolution)
        spent = time.perf_counter() - t0
    finally:
        for v, state in zip(checkers, saved, strict=True):
            if state is not None:
                v.set_state(state)
    if joined is None:
        return None
    return TimedMotion(kind, PlannedPath(joined.waypoints, joint.path.stats), joined,
                       sum(m.plan_s for m in motions), sum(m.timing_s for m in motions) + spent)


def line_checker(q_start: np.ndarray, target: np.ndarray, fk: ForwardKinematics, tolerance: float = 0.002) -> OnLine:
    """Whether the tool at q is on the line from where it is at ``q_start`` to ``target`` (4x4)."""
    return line_check(fk(np.asarray(q_start, dtype=float)), np.asarray(target, dtype=float), fk, tolerance)


def plan_timed_base_motion(
    start: np.ndarray,
    goal: np.ndarray,
    is_valid: IsValid,
    limits: JointLimits,
    bounds: tuple[tuple[float, float], tuple[float, float]],
    planner: str = "RRTConnect",
    time_limit: float = 1.0,
    resolution: float = 0.02,
    blended: bool = False,
    carry: CarryLimit | None = None,
    routes: Routes | None = None,
    attempts: int = 3,
) -> TimedMotion:
    """An SE(2) base motion, timed stopping at waypoints (turn, drive, turn stay exact) or, with
    ``blended``, through them (re-checked with ``is_valid`` and the limits, stopping as the fallback).
    With ``carry`` (a friction-held stack on board) it is blended and slowed until the held object's
    acceleration is within the stack's friction limit (:func:`tamp.motion.carry_limits.carry_timing`).

    The path's yaw starts at ``start``'s and stays inside ``limits``' yaw bounds. ``routes``:
    candidate paths tried before the sampling planner (:func:`tamp.motion.planning.plan_base_path`);
    ``attempts`` = 0: no sampling planner (the straight line and the routes only).
    """
    yaw_bounds = (float(limits.position_min[2]), float(limits.position_max[2]))
    return _planned_and_timed(
        "base", lambda: plan_base_path(start, goal, is_valid, bounds, planner=planner, time_limit=time_limit,
                                       resolution=resolution, yaw_bounds=yaw_bounds, routes=routes,
                                       attempts=attempts),
        limits, is_valid, blended, resolution, carry)
