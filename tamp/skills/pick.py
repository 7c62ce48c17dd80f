"""The pick skill: a complete, timed command to grasp an object (with the stack on it) and lift it.

Backtracks over base poses x grasps (tamp.skills.candidates, tamp.grasps.grasps_for): a candidate
is cheap-filtered by IK (pre-grasp, grasp, not on a joint limit, lift) and then planned whole
inside ``World.saved()``: open, drive (only when the base must move; with the arm where the last
place left it when that drive is free, else tucked first; without a drive the arm goes straight
from there), transit to the pre-grasp (the tuck and the transit run during the drive where their
whole-body sweep is free: tamp.skills.alongside; one that is not runs into the approach without
stopping where that is kept: MotionPlanner.joined), approach, close, attach, lift. With ``then`` (a callable planning the next command from the lifted state, e.g. the place
that follows), the candidate counts only if that command is feasible too, so a pick never starts
when its object cannot then be put where the plan wants it; ``then`` runs first (from the lifted
state set kinematically), and a grasp after which it failed is not tried from other bases. Nothing moves; the world is left as
it was (tests/skills check it bit for bit).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from tamp.grasps import Grasp, grasps_for
from tamp.motion.planning import PlanningFailure
from tamp.skills.alongside import run_alongside
from tamp.skills.candidates import LIFT, base_candidates, lifted, on_a_limit, same_base
from tamp.skills.command import KINEMATIC, PHYSICS, Attach, Close, Command, Infeasible, Motion, Open
from tamp.skills.drive import at_home, tuck
from tamp.skills.planner import MotionPlanner

Then = Callable[[], "Command | Infeasible"]
REACH = "reach"  # the phase up to the pre-grasp (open, drive, transit: a transit joined with the approach is
# the main phase's): a drive back to the table may run it
THEN_TRIES = 2  # grasps per family whose follow-on command is searched before the family is dropped
THEN = "then: "  # the prefix of the rejections a pick counts once a look-ahead (``then``) was infeasible
GRIPPER_TOL = 1e-4  # m: the fingers this close to a grasp's width need no move (the finger joints settle to ~1e-6)


def failed_a_look_ahead(out: Infeasible) -> bool:
    """Whether a refused pick had a candidate whose look-ahead ``then`` was infeasible (without one,
    planning it again with another ``then`` fails the same way)."""
    return any(reason.startswith(THEN) for reason, _ in out.counts)


def pick(world, mp: MotionPlanner, object_id: str, *, riders: tuple[str, ...] = (), support: str = "table",
         then: Then | None = None, bases: list[np.ndarray] | None = None,
         grasp_filter: Callable[[Grasp], bool] | None = None, then_tries: int = THEN_TRIES) -> Command | Infeasible:
    """Grasp ``object_id`` (resting on ``support``; ``riders`` on it ride along) and lift it.

    Returns the first feasible :class:`Command` (with ``then``'s command feasible from its end
    state; ``then`` is called for each candidate just before its pick is planned, so its last call
    is the returned pick's) or :class:`Infeasible` with the rejection counts. ``bases``: standing poses to try
    instead of the default candidates; ``grasp_filter``: keep only the grasps it accepts;
    ``then_tries``: after this many grasps of one family (rim, chord45, ..., handle) with ``then``
    infeasible the family is not tried further (each try is a whole place search: a support edge
    the hand cannot build costs a bounded time).
    """
    why: Counter = Counter()
    riders = tuple(riders)
    with world.saved():
        base0, arm0, width0 = world.robot_state()
        pose = world.object_pose(object_id)
        if bases is None:
            bases = base_candidates(world, pose[:2, 3], "table", base0)
        grasps = [g for g in grasps_for(world.category(object_id)) if (g.stack or not riders)
                  and (grasp_filter is None or grasp_filter(g))]
        base_ok = mp.checker("base")
        home = world.config.home
        dead_ends: set[str] = set()  # grasps after which ``then`` was infeasible
        failed: Counter = Counter()  # look-ahead failures per grasp family
        last_then = None

        def spent(g: Grasp) -> bool:  # ``then`` failed after it, or after then_tries grasps of its family
            return then is not None and (g.name in dead_ends or failed[_family(g)] >= then_tries)

        for base in bases:
            if then is not None and grasps and all(spent(g) for g in grasps):
                why[f"{THEN}infeasible with every grasp"] += 1
                break  # no grasp is left whose follow-on command may be feasible
            world.set_robot(base=base0, arm=arm0, gripper=width0)
            world.set_robot(arm=home)
            if not base_ok(base):
                why["base pose collides"] += 1
                continue
            for g in grasps:
                if spent(g):
                    why[f"{THEN}infeasible with this grasp"] += 1  # before its IK: the outcome is known
                    continue
                world.set_robot(base=base, arm=home, gripper=g.width)
                free = mp.checker()
                touch = mp.checker(allowed=[("robot", object_id)])
                q_pre = mp.ik(pose @ g.pregrasp_in_object(), [home], free)
                if q_pre is None:
                    why["pre-grasp: no collision-free IK"] += 1
                    continue
                tcp = pose @ g.tcp_in_object
                q_grasp = mp.ik(tcp, [q_pre], touch, attempts=1)
                if q_grasp is None or np.abs(q_grasp - q_pre).max() > 1.0:
                    why["grasp: no collision-free IK near the pre-grasp"] += 1
                    continue
                if on_a_limit(world, q_grasp):
                    why["grasp: on a joint limit"] += 1
                    continue
                if mp.ik(lifted(tcp, LIFT / 2), [q_grasp], None, attempts=1) is None:
                    why["lift: no IK"] += 1
                    continue
                if then is not None:
                    nxt = _look_ahead(world, mp, object_id, riders, support, base, g, q_grasp, then)
                    if not nxt:
                        dead_ends.add(g.name)  # the place does not depend on where the pick stood
                        failed[_family(g)] += 1
                        why[f"{THEN}{nxt.reason}"] += 1
                        last_then = nxt
                        continue
                with world.saved():
                    world.set_robot(base=base0, arm=arm0, gripper=width0)
                    cmd = _plan(world, mp, object_id, riders, support, base, g, q_pre, tcp, why)
                if cmd is not None:
                    return cmd
    then_why = f" and then a feasible next command (last: {last_then.message()})" if last_then is not None else ""
    return Infeasible("pick", f"no base pose and grasp of {object_id} gives a feasible pick" + then_why,
                      (object_id, *riders), tuple(sorted(why.items())))


def lift_checker(mp: MotionPlanner, oid: str, support: str):
    """The lift's collision checker once ``oid`` is grasped: it may touch ``support`` and the hand."""
    return mp.checker(allowed=[(oid, support), ("robot", oid)])


def _family(g: Grasp) -> str:
    """The grasp's family: rim, chord45, ..., handle, knob, corner."""
    return g.name.rsplit("_", 1)[0]


def _look_ahead(world, mp: MotionPlanner, oid: str, riders, support: str, base, g, q_grasp, then: Then):
    """``then()`` from the lifted state of this candidate (set kinematically), before any pick motion is planned."""
    with world.saved():
        world.set_robot(base=base, arm=q_grasp, gripper=g.hold_width)
        world.attach(oid, riders=list(riders))
        grasped = world.robot.tcp_transform()
        lift = lift_checker(mp, oid, support)
        for dz in (LIFT, LIFT / 2):
            try:
                mp.arm_line(lifted(grasped, dz), lift, "retreat", "lift")
                break
            except PlanningFailure:
                world.set_robot(arm=q_grasp)
        else:
            return Infeasible("pick", "lift: no straight line up", (oid,))
        return then()


def _drive_to(world, mp: MotionPlanner, base, oid: str) -> list:
    """The drive to ``base``: with the arm where the last place left it when the straight line or a
    route round the table is free with it out (no tuck home and back out again), else tucked first."""
    arm = world.robot.arm_q()
    if not at_home(world):
        try:
            m = mp.drive(base, mp.checker("base"), f"drive to {oid} (arm out)", sample=False)
            return [m] if m is not None else []
        except PlanningFailure:
            world.set_robot(arm=arm)
    steps = list(tuck(world, mp, f"tuck before driving to {oid}"))
    m = mp.drive(base, mp.checker("base"), f"drive to {oid}")
    return steps + ([m] if m is not None else [])


def _plan(world, mp: MotionPlanner, oid: str, riders, support: str, base, g, q_pre, tcp, why: Counter):
    """The whole pick from the current state, or None (the reason counted in ``why``)."""
    stage = "drive"
    stays = same_base(base, world.robot.base_pose())
    try:  # the arm stays out (where the last place left it) when the base need not move
        # the fingers open to the grasp's width first, in the time the hand takes (a real Franka Hand
        # must be commanded there too: the approach was checked with the fingers that wide)
        width = world.robot.gripper_width()
        world.set_robot(gripper=g.width)
        steps = [Open(g.width, f"open for {g.name}")] if abs(width - g.width) > GRIPPER_TOL else []
        steps += [] if stays else _drive_to(world, mp, base, oid)
        stage = "transit"
        free = mp.checker()
        try:
            transit = mp.arm_to(q_pre, free, "transit", f"pre-grasp {oid} ({g.name})")
        except PlanningFailure:
            if at_home(world):
                raise
            # no way found from where the last place (or an arm-out drive) left the arm: by way of home
            steps += tuck(world, mp, f"tuck before the pre-grasp of {oid}")
            transit = mp.arm_to(q_pre, free, "transit", f"pre-grasp {oid} ({g.name})")
        steps = [replace(st, phase=REACH) for st in run_alongside(world, [*steps, transit])]
        stage = "approach"
        touch, label = mp.checker(allowed=[("robot", oid)]), f"approach {oid}"
        approach = mp.arm_line(tcp, touch, "approach", label)
        last = steps[-1]
        joined = mp.joined(None, None, last, free, approach, touch, "approach") \
            if isinstance(last, Motion) and last.motion is transit.motion else None  # not run during the drive
        steps[-1:] = [joined] if joined is not None else [last, approach]
        steps.append(Close(oid, f"grasp {oid}"))
        world.set_robot(gripper=g.hold_width)
        world.attach(oid, riders=list(riders))
        steps.append(Attach(oid, tuple(riders)))
        stage = "lift"
        mode = PHYSICS if riders else KINEMATIC
        lift = lift_checker(mp, oid, support)
        grasped = world.robot.tcp_transform()
        q_grasped = world.robot.arm_q()
        try:
            steps.append(mp.arm_line(lifted(grasped, LIFT), lift, "retreat", f"lift {oid}", mode))
        except PlanningFailure:  # near the edge of the workspace: lift half as high
            world.set_robot(arm=q_grasped)
            steps.append(mp.arm_line(lifted(grasped, LIFT / 2), lift, "retreat", f"lift {oid} (half height)", mode))
    except PlanningFailure as exc:
        why[f"{stage}: {exc.reason}"] += 1
        return None
    return Command("pick", (oid, *riders), tuple(steps), base=np.asarray(base, float), grasp=g, support=support)
