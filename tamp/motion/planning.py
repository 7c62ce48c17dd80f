"""Collision-free paths with OMPL 2.0: straight line first, then a named planner, then simplification.

Planners take an ``is_valid(q) -> bool`` callable, so they run against any collision model (the
PyBullet world, a test's analytic obstacle). Joint-space arm paths and SE(2) base paths share one
pipeline. Failures are explicit exceptions (invalid start, invalid goal, no path within the budget); an
approximate OMPL solution is never returned. OMPL objects live only inside these functions.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from robots.kinematics import wrap_angle

IsValid = Callable[[np.ndarray], bool]

PLANNERS: tuple[str, ...] = (
    "RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "BITstar", "PRM", "PRMstar", "KPIECE1",
    "BKPIECE1", "LBKPIECE1", "FMT", "BFMT", "SORRTstar", "AORRTC",
)


SIMPLIFY_MODES: tuple[str, ...] = ("fast", "max", "none")


class PlanningFailure(RuntimeError):
    """A motion could not be planned; ``reason`` is one of the subclasses' short names."""

    reason = "failure"

    def __init__(self, message: str, attempts: int = 0, checks: int = 0) -> None:
        super().__init__(message)
        self.attempts = attempts
        self.checks = checks


class InvalidStartError(PlanningFailure):
    reason = "invalid_start"


class InvalidGoalError(PlanningFailure):
    reason = "invalid_goal"


class NoPathError(PlanningFailure):
    """No exact path within the (retried) time limit; OMPL's approximate paths are discarded."""

    reason = "no_path"


class UnreachablePoseError(PlanningFailure):
    """A Cartesian motion's pose has no IK solution (or only a discontinuous one)."""

    reason = "unreachable"


@dataclass(frozen=True)
class PlanStats:
    """What planning cost: which stage produced the path, times in seconds, validity checks."""

    planner: str
    straight_line: bool
    solve_s: float = 0.0
    simplify_s: float = 0.0
    attempts: int = 0
    checks: int = 0
    goal_index: int = 0


@dataclass(frozen=True, eq=False)
class PlannedPath:
    """Waypoints (N, dof) of a piecewise-linear collision-free path, with its planning stats."""

    waypoints: np.ndarray
    stats: PlanStats = field(default_factory=lambda: PlanStats("none", True))
    dense: np.ndarray | None = None  # a Cartesian line's IK points (every centimetre), the waypoints reduced from

    @property
    def length(self) -> float:
        return float(np.sum(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)))


class _CountingCheck:
    """Wraps ``is_valid`` to count calls and always hand OMPL a real ``bool``."""

    def __init__(self, is_valid: IsValid) -> None:
        self.is_valid = is_valid
        self.calls = 0

    def __call__(self, q: np.ndarray) -> bool:
        self.calls += 1
        return bool(self.is_valid(q))


def seed_planners(seed: int) -> None:
    """Seed OMPL's process-wide seed generator, so the planners set up after the call sample the
    same stream whatever ran before in the process: seeding again with the same seed starts that
    stream again (two runs of one seed in one process plan alike). OMPL reports an error when
    sampling has already started, because RNGs made before keep their streams; no planner here
    outlives the call that set it up, so that report is silenced."""
    from ompl import util as ou

    if seed <= 0:
        raise ValueError(f"OMPL seed {seed}: must be a positive integer (0 means 'random' to OMPL)")
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(level)


def segment_states(a: np.ndarray, b: np.ndarray, resolution: float, difference=None) -> np.ndarray:
    """Points from a to b (both included) at most ``resolution`` apart (L2 of the difference)."""
    delta = (b - a) if difference is None else difference(a, b)
    n = max(1, math.ceil(float(np.linalg.norm(delta)) / resolution))
    return a + np.outer(np.linspace(0.0, 1.0, n + 1), delta)


def coarse_to_fine(n: int) -> list[int]:
    """0..n-1 ordered coarse to fine: every 2^k-th index for k from the largest down, each once."""
    seen = bytearray(n)
    order: list[int] = []
    step = 1 << max(n - 1, 1).bit_length()
    while step >= 1:
        for i in range(0, n, step):
            if not seen[i]:
                seen[i] = 1
                order.append(i)
        step //= 2
    return order


def path_is_free(waypoints: np.ndarray, is_valid: IsValid, resolution: float, difference=None) -> bool:
    """Whether every state of :func:`first_invalid_on_path` is valid: the same states, checked
    coarse to fine, so a blocked path (a straight line or a route round the table, metres long) is
    usually refused after a few checks instead of after every state up to the obstacle."""
    parts = [segment_states(a, b, resolution, difference) for a, b in zip(waypoints[:-1], waypoints[1:], strict=True)]
    if not parts:
        return True  # no segment: nothing to check (as first_invalid_on_path)
    states = np.vstack([parts[0], *(p[1:] for p in parts[1:])])  # a junction once
    return all(is_valid(states[i]) for i in coarse_to_fine(len(states)))


def first_invalid_on_path(
    waypoints: np.ndarray, is_valid: IsValid, resolution: float, difference=None
) -> np.ndarray | None:
    """The first invalid state on the piecewise-linear path checked densely, or None if it is free."""
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        for q in segment_states(a, b, resolution, difference):
            if not is_valid(q):
                return q
    return None


def reduce_waypoints(count: int, segment_ok: Callable[[int, int], tuple[bool, int]]) -> list[int]:
    """Indices of the ``count`` dense states to keep (0 and the last always): a segment (a, b) is
    kept whole when ``segment_ok(a, b)`` says so, else split at the index it names (a < split < b)
    and both halves judged again (Douglas-Peucker in joint space); neighbours are never judged."""
    keep, stack = {0, count - 1}, [(0, count - 1)]
    while stack:
        a, b = stack.pop()
        if b - a <= 1:
            continue
        ok, split = segment_ok(a, b)
        if not ok:
            split = min(b - 1, max(a + 1, split))
            keep.add(split)
            stack += [(a, split), (split, b)]
    return sorted(keep)


def _in_bounds(q: np.ndarray, low: np.ndarray, high: np.ndarray) -> bool:
    return bool(np.all(q >= low) and np.all(q <= high))


Routes = Callable[[np.ndarray, np.ndarray], Sequence[np.ndarray]]  # (start, goal) -> (K, 2) interior xy waypoints


def _route_path(start: np.ndarray, goal: np.ndarray, xy: np.ndarray, difference=None) -> np.ndarray:
    """An SE(2) path from ``start`` through the interior points ``xy`` to ``goal``, the yaw turning
    evenly with the distance driven (the shorter turn with ``difference``, OMPL's SE(2))."""
    pts = np.vstack([start[:2], xy.reshape(-1, 2), goal[:2]])
    run = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    u = run / run[-1] if run[-1] > 0 else np.linspace(0.0, 1.0, len(pts))
    turn = (difference(start, goal) if difference is not None else goal - start)[2]
    yaw = start[2] + u * turn
    if difference is not None:
        yaw = wrap_angle(yaw)
    path = np.column_stack([pts, yaw])
    path[0], path[-1] = start, goal
    return path


START_SLACK = 1e-3  # rad (or m): how far past a bound a measured start may read and still be planned from


def clamp_start(q: np.ndarray, low: np.ndarray, high: np.ndarray, slack: float = START_SLACK) -> np.ndarray:
    """``q`` clamped into the bounds when it lies at most ``slack`` outside them (a joint that
    ended on its limit reads a hair past it after a physics motion: joint 7 at -2.8973 refused every
    later arm motion on generated scene n12 H4 seed 9232); further out it is returned as it is."""
    q = np.asarray(q, dtype=float)
    if np.all(q >= low - slack) and np.all(q <= high + slack):
        return np.clip(q, low, high)
    return q


@dataclass(frozen=True)
class _Space:
    """How to build an OMPL space and move states between it and numpy."""

    dof: int
    low: np.ndarray
    high: np.ndarray
    kind: str  # "joint" or "se2"

    def build(self):
        from ompl import base as ob

        if self.kind == "se2":
            space = ob.SE2StateSpace()
            bounds = ob.RealVectorBounds(2)
            for i in range(2):
                bounds.setLow(i, float(self.low[i]))
                bounds.setHigh(i, float(self.high[i]))
        else:
            space = ob.RealVectorStateSpace(self.dof)
            bounds = ob.RealVectorBounds(self.dof)
            for i in range(self.dof):
                bounds.setLow(i, float(self.low[i]))
                bounds.setHigh(i, float(self.high[i]))
        space.setBounds(bounds)
        return space

    def to_numpy(self, state) -> np.ndarray:
        if self.kind == "se2":
            return np.array([state.getX(), state.getY(), state.getYaw()])
        return np.array(state[0 : self.dof])

    def fill(self, state, q: np.ndarray) -> None:
        if self.kind == "se2":
            state.setXY(float(q[0]), float(q[1]))
            state.setYaw(float(q[2]))
        else:
            state[0 : self.dof] = [float(x) for x in q]


def _se2_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """b - a with the yaw difference wrapped to [-pi, pi] (the shorter turn)."""
    d = b - a
    d[2] = wrap_angle(d[2])
    return d


def _unwrap_yaw(path: np.ndarray) -> np.ndarray:
    out = path.copy()
    out[:, 2] = np.unwrap(path[:, 2])
    return out


def _make_planner(name: str, si):
    from ompl import geometric as og

    if name not in PLANNERS or not hasattr(og, name):
        raise ValueError(f"planner {name!r}: choose one of {', '.join(PLANNERS)}")
    return getattr(og, name)(si)


def _plan(
    space: _Space,
    start: np.ndarray,
    goals: Sequence[np.ndarray],
    is_valid: IsValid,
    planner: str,
    time_limit: float,
    attempts: int,
    resolution: float,
    simplify: str,
    difference=None,
    routes: Routes | None = None,
) -> PlannedPath:
    if simplify not in SIMPLIFY_MODES:
        raise ValueError(f"simplify {simplify!r}: use one of {', '.join(SIMPLIFY_MODES)}")
    check = _CountingCheck(is_valid)
    if planner not in PLANNERS:
        raise ValueError(f"planner {planner!r}: choose one of {', '.join(PLANNERS)}")
    start = clamp_start(start, space.low, space.high)
    if not _in_bounds(start, space.low, space.high) or not check(start):
        where = "outside the bounds" if not _in_bounds(start, space.low, space.high) else "in collision"
        raise InvalidStartError(f"start {np.round(start, 4).tolist()} is {where}", 0, check.calls)
    valid_goals = []
    for k, g in enumerate(goals):
        if _in_bounds(g, space.low, space.high) and check(g):
            valid_goals.append((k, g))
    if not valid_goals:
        raise InvalidGoalError(
            f"all {len(goals)} goal configuration(s) are outside the bounds or in collision", 0, check.calls
        )
    for k, g in valid_goals:  # a direct, densely checked straight line first
        line = np.stack([start, g])
        if path_is_free(line, check, resolution, difference):
            return PlannedPath(line, PlanStats("straight_line", True, checks=check.calls, goal_index=k))
    for k, g in valid_goals if routes is not None else ():  # then the caller's routes, densely checked
        for xy in routes(start, g):
            path = _route_path(start, g, np.asarray(xy, dtype=float), difference)
            if _in_bounds(path, space.low, space.high) and path_is_free(path, check, resolution, difference):
                return PlannedPath(path, PlanStats("route", False, checks=check.calls, goal_index=k))
    if attempts <= 0:
        raise NoPathError("neither the straight line nor a route is free (no sampling planner asked for)",
                          0, check.calls)
    last_error = ""
    for k, g in valid_goals:
        try:
            return _ompl_solve(space, start, g, k, check, planner, time_limit, attempts, resolution, simplify)
        except NoPathError as exc:
            last_error = str(exc)
    raise NoPathError(last_error, attempts * len(valid_goals), check.calls)


CHECKS_PER_SECOND = 10_000  # validity checks one second of planning budget buys (~100 us each here)
WALL_BACKSTOP = 10.0  # x the budget's seconds: the wall-clock limit behind it (pathologically slow checks)
TIMED_PLANNERS = ("PRM", "PRMstar")  # grow their roadmap in a second thread: a Python condition would deadlock


def _budget(check: _CountingCheck, seconds: float, t0: float, planner: str):
    """Stop a solve after ``seconds`` x CHECKS_PER_SECOND validity checks, not after wall time: the
    same seed then gives the same paths however loaded the machine is (a time limit made a hard
    query's outcome depend on the load). A wall-clock backstop of WALL_BACKSTOP x ``seconds`` stays.
    :data:`TIMED_PLANNERS` keep OMPL's wall-clock limit (their results depend on the load)."""
    from ompl import base as ob

    if planner in TIMED_PLANNERS:
        return ob.timedPlannerTerminationCondition(seconds)
    stop_at = check.calls + max(1, int(seconds * CHECKS_PER_SECOND))
    deadline = t0 + WALL_BACKSTOP * seconds
    return ob.PlannerTerminationCondition(lambda: check.calls >= stop_at or time.perf_counter() > deadline)


def _ompl_solve(space, start, goal, goal_index, check, planner, time_limit, attempts, resolution, simplify):
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)
    ospace = space.build()
    ss = og.SimpleSetup(ospace)
    ss.setStateValidityChecker(lambda s: check(space.to_numpy(s)))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(resolution / ospace.getMaximumExtent())
    s0, s1 = ospace.allocState(), ospace.allocState()
    space.fill(s0, start)
    space.fill(s1, goal)
    ss.setStartAndGoalStates(s0, s1)
    ss.setPlanner(_make_planner(planner, si))
    solve_s, limit, tries = 0.0, float(time_limit), 0
    while tries < attempts:  # each retry continues the same search with twice the budget
        tries += 1
        t0 = time.perf_counter()
        ss.solve(_budget(check, limit, t0, planner))
        solve_s += time.perf_counter() - t0
        if ss.haveExactSolutionPath():
            break
        limit *= 2.0
    if not ss.haveExactSolutionPath():
        raise NoPathError(
            f"{planner} found no exact path in {attempts} attempt(s), {check.calls} validity checks and "
            f"{solve_s:.2f} s in total (last budget {limit / 2:.2f} s = {int(limit / 2 * CHECKS_PER_SECOND)} checks)",
            attempts, check.calls,
        )
    path = ss.getSolutionPath()
    t0 = time.perf_counter()
    if simplify == "max":
        ss.simplifySolution()  # OMPL's full loop until nothing improves (slow with ~100 us checks)
        path = ss.getSolutionPath()
    elif simplify == "fast":  # a fixed short sequence: most of the length gain at a fraction of the checks
        simplifier = og.PathSimplifier(si)
        simplifier.reduceVertices(path)
        simplifier.ropeShortcutPath(path)
        simplifier.reduceVertices(path)
    simplify_s = time.perf_counter() - t0 if simplify != "none" else 0.0
    pts = np.array([space.to_numpy(path.getState(i)) for i in range(path.getStateCount())])
    stats = PlanStats(planner, False, solve_s, simplify_s, tries, check.calls, goal_index)
    return PlannedPath(pts, stats)


def _goal_list(goal: np.ndarray | Sequence[np.ndarray], dof: int) -> list[np.ndarray]:
    arr = np.asarray(goal, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != dof or len(arr) == 0:
        raise ValueError(f"goal must be one {dof}-vector or a list of them, got shape {arr.shape}")
    return list(arr)


def plan_joint_path(
    start: np.ndarray,
    goal: np.ndarray | Sequence[np.ndarray],
    is_valid: IsValid,
    bounds: tuple[np.ndarray, np.ndarray],
    planner: str = "RRTConnect",
    time_limit: float = 1.0,
    seed: int | None = None,
    resolution: float = 0.02,
    attempts: int = 3,
    simplify: str = "fast",
) -> PlannedPath:
    """A collision-free joint path from ``start`` to ``goal`` (or the first reachable of several goals).

    ``bounds`` = (low, high) per joint; ``resolution`` = the largest joint-space step (L2, rad)
    between checked states on a motion. Tries the straight line, then ``planner`` for
    ``time_limit`` s, doubling the time for up to ``attempts`` tries, then simplifies
    (``simplify``: "fast" = reduce vertices, rope shortcut, reduce vertices; "max" = OMPL's
    simplifyMax; "none"). Raises InvalidStartError, InvalidGoalError or NoPathError.
    """
    if seed is not None:
        seed_planners(seed)
    low, high = (np.asarray(b, dtype=float) for b in bounds)
    q0 = np.asarray(start, dtype=float)
    space = _Space(len(q0), low, high, "joint")
    return _plan(space, q0, _goal_list(goal, len(q0)), is_valid, planner, time_limit, attempts,
                 resolution, simplify)


def plan_base_path(
    start: np.ndarray,
    goal: np.ndarray,
    is_valid: IsValid,
    bounds: tuple[tuple[float, float], tuple[float, float]],
    planner: str = "RRTConnect",
    time_limit: float = 1.0,
    seed: int | None = None,
    resolution: float = 0.02,
    attempts: int = 3,
    simplify: str = "fast",
    yaw_bounds: tuple[float, float] | None = None,
    routes: Routes | None = None,
) -> PlannedPath:
    """A collision-free SE(2) base path (x, y, yaw) with the same pipeline as the arm.

    ``bounds`` = ((x_min, x_max), (y_min, y_max)); the goal's yaw counts modulo a turn. The
    returned path starts exactly at ``start`` (its yaw as given) and its yaw is continuous, so it
    can be timed and driven directly. Without ``yaw_bounds`` yaw is free (OMPL's SE(2), shortest
    turns). With ``yaw_bounds`` (the base yaw joint's limits) yaw is planned as a bounded joint:
    every waypoint lies inside the limits, and the goal is the equivalent yaw inside them with the
    shortest turn that is reachable (the long way round only when the short one would pass a limit).
    ``routes``: candidate paths (interior xy points for a start and a goal) tried, densely checked,
    after the straight line and before the sampling planner.
    """
    if seed is not None:
        seed_planners(seed)
    (x0, x1), (y0, y1) = bounds
    q0 = np.asarray(start, dtype=float)
    if yaw_bounds is not None:
        return _plan_bounded_yaw(q0, goal, is_valid, (x0, x1, y0, y1), yaw_bounds, planner, time_limit,
                                 attempts, resolution, simplify, routes)
    low, high = np.array([x0, y0, -math.inf]), np.array([x1, y1, math.inf])
    space = _Space(3, low, high, "se2")
    planning_start, goals = q0.copy(), _goal_list(goal, 3)
    for q in (planning_start, *goals):
        q[2] = wrap_angle(q[2])  # OMPL's SE(2) yaw lives in [-pi, pi]
    result = _plan(space, planning_start, goals, is_valid, planner, time_limit, attempts,
                   resolution, simplify, _se2_difference, routes)
    path = _unwrap_yaw(result.waypoints)
    path[:, 2] += q0[2] - planning_start[2]  # whole turns: the same poses, continuous from the real start
    path[0] = q0
    return PlannedPath(path, result.stats)


YAW_LIMIT_SLACK = 1e-6  # rad: float rounding at a yaw limit (a drive to 2 pi left the base reading 2 pi + 3e-9)


def _plan_bounded_yaw(q0, goal, is_valid, xy, yaw_bounds, planner, time_limit, attempts, resolution,
                      simplify, routes=None) -> PlannedPath:
    """(x, y, yaw) planning with yaw a bounded joint: the goal's equivalent yaws inside the bounds are
    the goals, the shortest turn first, so the path is continuous from the real start and never
    passes the joint's limits."""
    lo, hi = (float(b) for b in yaw_bounds)
    q0 = q0.copy()
    q0[2] = clamp_start(q0[2:], np.array([lo]), np.array([hi]), YAW_LIMIT_SLACK)[0]  # a hair past its limit
    if not lo <= q0[2] <= hi:
        raise InvalidStartError(f"start yaw {q0[2]:.4f} is outside the base yaw limits [{lo:.4f}, {hi:.4f}]")
    goals = []
    for g in _goal_list(goal, 3):
        base = q0[2] + wrap_angle(g[2] - q0[2])  # the nearest equivalent
        turns = range(-math.ceil((hi - lo) / (2 * math.pi)) - 1, math.ceil((hi - lo) / (2 * math.pi)) + 2)
        equivalents = sorted((base + 2 * math.pi * k for k in turns), key=lambda y: (abs(y - q0[2]), y))
        goals += [np.array([g[0], g[1], y]) for y in equivalents if lo <= y <= hi]
    if not goals:
        raise InvalidGoalError(f"no equivalent of the goal yaw lies inside the base yaw limits [{lo}, {hi}]")
    x0, x1, y0, y1 = xy
    space = _Space(3, np.array([x0, y0, lo]), np.array([x1, y1, hi]), "joint")
    result = _plan(space, q0, goals, is_valid, planner, time_limit, attempts, resolution, simplify, routes=routes)
    return PlannedPath(result.waypoints, result.stats)
