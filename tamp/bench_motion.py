"""``tamp bench-motion``: random pick and place queries on generated simulator scenes.

It sits above the motion layer (it drives the simulator world and the skills), next to the
paper's benchmark (tamp/bench.py).

Per query: the base drives (SE(2) plan, arm tucked) to face a random object; then the same pick
and place skills as ``tamp run`` (tamp.skills) plan the whole pick (transit to the pre-grasp,
approach, grasp, lift; the base moves again if another standing pose is needed) and the place on
a free table spot in reach (transfer, lower, release, retreat back along the approach, transit
home); their motions are recorded and applied kinematically (no physics here). A query is
*reachable* when some candidate has collision-free IK; success = a command planned whole, every
motion timed inside the limits. Planning time is split into solve / simplify / timing; durations are compared
with TOPP-RA on the same paths (segments: exact path; spline: smooth path through the waypoints).
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from robots.config import arm_limits, base_limits
from robots.limits import JointLimits
from tamp.motion.collision import PAIRWISE
from tamp.motion.limit_check import first_violation
from tamp.motion.pipeline import (
    TimedMotion,
    plan_timed_base_motion,
    plan_timed_joint_motion,
)
from tamp.motion.planning import PlanningFailure, seed_planners
from tamp.motion.toppra_reference import toppra_segments_duration, toppra_spline_duration
from tamp.motion.trajectory import BLENDED
from tamp.motion.world_adapter import world_checker
from tamp.motion.world_kinematics import WorldKinematics

LIFT = 0.10  # m: lift straight up after grasping


class Unreachable(Exception):
    """No candidate (base pose, grasp, place pose) of a query had collision-free IK."""


class QueryFailure(PlanningFailure):
    """A reachable query whose every candidate failed in planning; ``reason``: the first planning reason."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


PLANNING_STAGES = ("tuck", "drive", "transit", "approach", "lift", "transfer", "lower", "retreat", "home")


def _outcome(inf) -> Exception:
    """Unreachable when IK rejected every candidate, else the planning failure that rejected one."""
    for reason, _ in inf.counts:
        stage, _, why = reason.partition(": ")
        if stage in PLANNING_STAGES:
            return QueryFailure(why or reason, f"{stage}: {inf.message()}")
    return Unreachable(inf.message())


class _Query(WorldKinematics):
    """One pick and place query: the world's kinematics plus the query's generator."""

    def __init__(self, world, rng: np.random.Generator, limits: JointLimits):
        super().__init__(world, step_iterations=400)
        self.rng, self.limits = rng, limits


def _free_spot(world, oid: str, base: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
    """A table spot in front of the base where ``oid``'s footprint overlaps nothing (None if none found)."""
    from scenes.layout_sim import footprint_box

    x0, y0, x1, y1 = footprint_box(world.category(oid))
    gap = 0.06  # m between footprints: room for the outer finger and the hand
    table = world.layout.table
    others = [(k, p[:3, 3]) for k, p in world.object_poses().items() if k != oid]
    for _ in range(200):
        x = base[0] + rng.uniform(-0.45, 0.45)
        y = rng.uniform(table.center[1] - table.size[1] / 2 + 0.05, table.center[1] + 0.15)
        if not table.contains(x + x0, y + y0, 0.03) or not table.contains(x + x1, y + y1, 0.03):
            continue
        clear = True
        for k, p in others:
            a0, b0, a1, b1 = footprint_box(world.category(k))
            if x + x0 < p[0] + a1 + gap and p[0] + a0 < x + x1 + gap and y + y0 < p[1] + b1 + gap and p[1] + b0 < y + y1 + gap:
                clear = False
                break
        if clear:
            return np.array([x, y, table.height])
    return None


def _references(motion: TimedMotion, limits: JointLimits) -> dict[str, float]:
    from tamp.motion.timing import time_stop_at_waypoints

    pts, tr = motion.path.waypoints, motion.trajectory
    stop = tr if tr.timing != BLENDED else time_stop_at_waypoints(pts, limits)
    return {
        "duration": tr.duration,
        "stop": stop.duration,
        "toppra_segments": toppra_segments_duration(pts, limits),
        "toppra_spline": toppra_spline_duration(pts, limits),
    }


def _record(motion: TimedMotion, limits: JointLimits, checks: int, check_s: float) -> dict[str, Any]:
    tr = motion.trajectory
    bad = first_violation(tr.q, tr.dq, tr.ddq, limits, tr.dt)
    rec = {
        "kind": motion.kind, "stage": motion.path.stats.planner, "straight_line": motion.path.stats.straight_line,
        "waypoints": len(motion.path.waypoints), "solve_s": motion.solve_s, "simplify_s": motion.simplify_s,
        "plan_s": motion.plan_s, "timing_s": motion.timing_s, "timing": tr.timing, "requested": tr.requested,
        "fallback": tr.note, "fallback_full": tr.note, "checks": checks, "check_s": check_s, "violation": bad.message(tr.dt) if bad else "",
    }
    if motion.path.stats.planner != "cartesian" and motion.kind != "base":
        rec.update(_references(motion, limits))  # TOPP-RA references: reference only, not timed
    else:
        rec.update(duration=tr.duration)
    return rec


def _run_query(world, q: _Query, limits: JointLimits, blimits: JointLimits, planner: str, time_limit: float,
               records: list, exports: list) -> None:
    """One pick and place; appends a record per motion; raises Unreachable or PlanningFailure.

    A PlanningFailure gets ``after``: the label of the last motion that succeeded before it.
    """
    stage = ["start"]
    try:
        _pick_and_place(world, q, limits, blimits, planner, time_limit, records, exports, stage)
    except PlanningFailure as exc:
        exc.after = stage[0]
        raise


def _apply(world, cmd, limits: JointLimits, blimits: JointLimits, records: list, exports: list, stage: list) -> None:
    """Record a skill command's motions and apply its end states kinematically (no physics here)."""
    from tamp.motion.export import GripperEvent
    from tamp.skills.command import Attach, Close, Detach, Motion, Open, Together

    speed = world.config.gripper.max_speed
    steps = [m for s in cmd.steps for m in (s.in_sequence() if isinstance(s, Together) else (s,))]
    for step in steps:  # a drive with arm motions during it as planned, one after another
        if isinstance(step, Motion):
            lim = blimits if step.group == "base" else limits
            records.append(_record(step.motion, lim, step.motion.path.stats.checks, 0.0))
            exports.append((step.motion, lim, step.label))
            world.set_robot(**{step.group: step.motion.trajectory.q[-1]})
            stage[0] = step.label
        elif isinstance(step, Open):
            exports.append(GripperEvent("move", step.width, speed, label=step.label))
            world.set_robot(gripper=step.width)
        elif isinstance(step, Close):
            exports.append(GripperEvent("grasp", cmd.grasp.contact_width, speed, force=world.config.gripper.grasp_force,
                                        label=step.object_id))
            world.set_robot(gripper=cmd.grasp.hold_width)
        elif isinstance(step, Attach):
            world.attach(step.object_id, riders=list(step.riders))
        elif isinstance(step, Detach):
            world.detach()


def _pick_and_place(world, q, limits, blimits, planner, time_limit, records, exports, stage) -> None:
    from robots.kinematics import yaw_of
    from tamp.grasps import place_on_surface
    from tamp.skills import MotionPlanner, pick, place

    rng, home = q.rng, world.config.home
    oid = str(rng.choice(sorted(world.objects)))
    target = world.object_pose(oid)[:3, 3]
    table = world.layout.table
    base_goal = np.array([np.clip(target[0], table.center[0] - table.size[0] / 2 + 0.2,
                                  table.center[0] + table.size[0] / 2 - 0.2), world.layout.robot_start[1], np.pi / 2])
    world.set_robot(arm=home)
    bcheck = world_checker(world, "base")
    bounds = ((table.center[0] - table.size[0], table.center[0] + table.size[0]), (-3.0, world.layout.cabinet.center[1] + 1.0))
    m = plan_timed_base_motion(q.base(), base_goal, bcheck, blimits, bounds, planner=planner, time_limit=time_limit)
    records.append(_record(m, blimits, bcheck.checks, bcheck.seconds))
    exports.append((m, blimits, f"drive to {oid}"))
    world.set_robot(base=m.trajectory.q[-1])
    stage[0] = f"drive to {oid}"

    mp = MotionPlanner(world, planner=planner, time_limit=time_limit)
    mp.join_lines = False  # each stage (transit, approach, lift, ...) measured on its own
    cmd = pick(world, mp, oid)  # the pick skill: tamp run's own
    if not cmd:
        raise _outcome(cmd)
    _apply(world, cmd, limits, blimits, records, exports, stage)
    last = None
    for _ in range(4 * RETRIES):  # a free table spot in front of the base
        spot = _free_spot(world, oid, q.base(), rng)
        if spot is None:
            break
        goal = place_on_surface(spot[0], spot[1], table.height)
        put = place(world, mp, goal, "table", "table", open_width=cmd.grasp.width, yaws=[yaw_of(world.object_pose(oid))])
        if put:
            _apply(world, put, limits, blimits, records, exports, stage)
            return
        last = put
    if last is None:
        raise Unreachable(f"no free table spot for {oid}")
    raise _outcome(last)


RETRIES = 5  # table spots (x4) tried for the place before a query fails


def _random_pairs(world, rng: np.random.Generator, limits: JointLimits, n: int, planner: str,
                  time_limit: float, records: list, outcomes: Counter) -> None:
    """``n`` random collision-free arm (start, goal) pairs whose straight line collides: planner work."""
    from tamp.motion.planning import first_invalid_on_path

    check = world_checker(world, "arm")
    for _ in range(n):
        for _ in range(1000):
            a, b = rng.uniform(limits.position_min, limits.position_max, (2, limits.dof))
            if check(a) and check(b) and first_invalid_on_path(np.stack([a, b]), check, 0.02) is not None:
                break
        check.checks, check.seconds = 0, 0.0
        try:
            m = plan_timed_joint_motion(a, b, check, limits, "random_pair", planner, time_limit)
        except PlanningFailure as exc:
            outcomes[exc.reason] += 1
            continue
        outcomes["ok"] += 1
        records.append(_record(m, limits, check.checks, check.seconds))
    world.set_robot(arm=world.config.home)


def _compare_methods(world, rng: np.random.Generator, limits: JointLimits, n: int) -> dict[str, Any]:
    """The same random arm states through the checker's two methods, broadphase and pairwise."""
    checkers = {"broadphase": world_checker(world), "pairwise": world_checker(world, method=PAIRWISE)}
    states = rng.uniform(limits.position_min, limits.position_max, (n, limits.dof))
    answers = {name: [c(s) for s in states] for name, c in checkers.items()}
    world.set_robot(arm=world.config.home)
    differ = [i for i in range(n) if len({answers[k][i] for k in answers}) > 1]
    return {"states": n, "agree": n - len(differ), "valid": int(sum(answers["broadphase"])),
            "disagreements": [{"scene": world.scene.name, "q": states[i].tolist(),
                               **{k: answers[k][i] for k in answers}} for i in differ],
            **{f"{name}_s": c.seconds for name, c in checkers.items()}}


def _stats(values) -> dict[str, float]:
    arr = np.asarray(list(values), dtype=float)
    if arr.size == 0:
        return {"n": 0}
    return {"n": int(arr.size), "median": float(np.median(arr)), "p95": float(np.percentile(arr, 95)),
            "max": float(arr.max()), "mean": float(arr.mean())}


def _ms(values) -> dict[str, float]:
    return {k: (v * 1000 if k != "n" else v) for k, v in _stats(values).items()}


def _planning_section(rows: list[dict]) -> dict[str, Any]:
    """Planning cost and trajectory quality of OMPL-pipeline motions (straight line or planner)."""
    multi = [r for r in rows if r["waypoints"] > 2]

    def ratio(sel, num, den):
        return _stats(r[num] / r[den] for r in sel if r.get(den, 0) > 0)

    return {
        "motions": len(rows),
        "straight_line_fraction": (sum(r["straight_line"] for r in rows) / len(rows)) if rows else None,
        "ms": {"solve": _ms(r["solve_s"] for r in rows), "simplify": _ms(r["simplify_s"] for r in rows),
               "plan_total": _ms(r["plan_s"] for r in rows), "timing": _ms(r["timing_s"] for r in rows),
               "plan_plus_timing": _ms(r["plan_s"] + r["timing_s"] for r in rows),
               "planner_only_plan_plus_timing": _ms(r["plan_s"] + r["timing_s"] for r in rows if not r["straight_line"])},
        "blended": {"used": sum(r["timing"] == BLENDED for r in rows), "multi_waypoint": len(multi),
                    "used_multi_waypoint": sum(r["timing"] == BLENDED for r in multi),
                    "fallbacks": dict(Counter(r["fallback"].split(" at ")[0].split(":")[0].split(" (")[0]
                                              for r in rows if r["fallback"]))},
        "duration_ratios": {
            "final_vs_toppra_spline_multi_waypoint": ratio(multi, "duration", "toppra_spline"),
            "blended_only_vs_toppra_spline": ratio([r for r in multi if r["timing"] == BLENDED], "duration", "toppra_spline"),
            "stop_vs_toppra_spline_multi_waypoint": ratio(multi, "stop", "toppra_spline"),
            "final_vs_stop_multi_waypoint": ratio(multi, "duration", "stop"),
            "stop_vs_toppra_segments": ratio(rows, "stop", "toppra_segments"),
        },
        "duration_s": _stats(r["duration"] for r in rows),
    }


def summarise(records: list[dict], outcomes: Counter, pair_outcomes: Counter, compare: list[dict],
              queries: int, seed: int, wall_s: float) -> dict[str, Any]:
    """The benchmark's figures from the per-motion records (the numbers BENCHMARKS.md quotes)."""
    arm = [r for r in records if r["kind"] not in ("base", "random_pair")]
    planned = [r for r in arm if r["kind"] in ("transit", "transfer")]
    pairs = [r for r in records if r["kind"] == "random_pair"]
    reachable = queries - outcomes["unreachable"]
    checks = sum(r["checks"] for r in records)
    check_s = sum(r["check_s"] for r in records)
    cmp_states = sum(c["states"] for c in compare)
    return {
        "queries": queries, "seed": seed, "wall_s": wall_s,
        "pick_place": {
            "reachable": reachable, "succeeded": outcomes["ok"],
            "success_rate_reachable": outcomes["ok"] / reachable if reachable else None,
            "outcomes": dict(outcomes), "arm_motions": len(arm),
            "planned": _planning_section(planned),
            "cartesian_ms": {"plan": _ms(r["plan_s"] for r in arm if r["stage"] == "cartesian"),
                             "timing": _ms(r["timing_s"] for r in arm if r["stage"] == "cartesian")},
            "base_ms": {"plan_plus_timing": _ms(r["plan_s"] + r["timing_s"] for r in records if r["kind"] == "base")},
            "motion_duration_s": {k: _stats(r["duration"] for r in arm if r["kind"] == k)
                                  for k in ("transit", "transfer", "approach", "retreat")},
        },
        "random_pairs": {
            "queries": sum(pair_outcomes.values()), "outcomes": dict(pair_outcomes),
            "success_rate": pair_outcomes["ok"] / max(sum(pair_outcomes.values()), 1),
            **_planning_section(pairs),
        },
        "collision_checks": checks, "collision_checks_per_s": checks / check_s if check_s > 0 else None,
        "limit_violations": sum(bool(r["violation"]) for r in records),
        "limit_violation_examples": [f'{r["kind"]} ({r["stage"]}, {r["timing"]}): {r["violation"]}'
                                     for r in records if r["violation"]][:10],
        "collision_methods": {
            "states": cmp_states, "agree": sum(c["agree"] for c in compare),
            "disagreements": [d for c in compare for d in c["disagreements"]][:10],
            **{f"{name}_us": 1e6 * sum(c[f"{name}_s"] for c in compare) / max(cmp_states, 1)
               for name in ("broadphase", "pairwise")},
        },
    }


def _export(exports, out_dir: Path, index: int) -> None:
    """One folder per query: its motions and gripper commands in order."""
    from tamp.motion.export import GripperEvent, MotionSegment, export_motion

    kinds = {"home": "transit", "place": "approach"}
    events: list = []
    for item in exports:
        if isinstance(item, GripperEvent):
            events.append(item)
            continue
        m, lim, label = item
        if m.trajectory.samples < 2:
            continue  # already there (e.g. the base did not need to move)
        kind = "base" if m.kind == "base" else kinds.get(m.kind, m.kind)
        events.append(MotionSegment(kind, m.trajectory, lim, label=label))
    export_motion(events, out_dir / f"query_{index:04d}", metadata={"query": index})


def run_motion_bench(queries: int, seed: int, objects: int = 12, per_scene: int = 25, planner: str = "RRTConnect",
                     time_limit: float = 1.0, export_dir: str | None = None, max_height: int = 3,
                     pairs_per_scene: int = 10) -> dict[str, Any]:
    """Run the queries and return the summary (see :func:`summarise`)."""
    from tqdm import tqdm

    from scenes.layout_sim import generate_sim_scene
    from scenes.world import World

    seed_planners(seed)
    rng = np.random.default_rng(seed)
    limits, blimits = arm_limits(), base_limits()
    records: list[dict] = []
    outcomes: Counter = Counter()
    pair_outcomes: Counter = Counter()
    failures: list[dict] = []
    compare: list[dict] = []
    t0 = time.perf_counter()
    world = None
    try:
        for k in tqdm(range(queries), desc="queries", file=sys.stderr):
            if k % per_scene == 0:
                if world is not None:
                    world.close()
                world = World(generate_sim_scene(objects, max_height, seed * 1000 + k // per_scene))
                compare.append(_compare_methods(world, rng, limits, 100))
                _random_pairs(world, rng, limits, pairs_per_scene, planner, time_limit, records, pair_outcomes)
            snap = world.snapshot()
            q = _Query(world, rng, limits)
            exports: list = []
            mark = len(records)
            try:
                _run_query(world, q, limits, blimits, planner, time_limit, records, exports)
                outcomes["ok"] += 1
                if export_dir:
                    _export(exports, Path(export_dir), k)
            except Unreachable:
                del records[mark:]
                outcomes["unreachable"] += 1
                world.restore(snap)
            except PlanningFailure as exc:  # a reachable query that failed: counts against success
                outcomes[f"failed:{exc.reason}"] += 1
                failures.append({"query": k, "reason": exc.reason, "after": getattr(exc, "after", ""),
                                 "message": str(exc)})
                world.restore(snap)
    finally:
        if world is not None:
            world.close()
    summary = summarise(records, outcomes, pair_outcomes, compare, queries, seed, time.perf_counter() - t0)
    summary["pick_place"]["failures"] = failures
    return summary
