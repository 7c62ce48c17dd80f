"""The place skill: a complete, timed command to put the held object (and its riders) down.

Targets: centred on another object (``support`` = its id), on the table at a spot, or in a cabinet
slot (``surface`` 'cabinet', ``expected_xy`` the slot centre). The place pose is computed from the
object's *measured* pose in the hand (``world.grasp.tcp_to_object``, taken when the fixed
constraint was made after the fingers closed in physics), so a stack ends centred whatever the
grasp's few millimetres of slip. Backtracks over base poses (a matched one that keeps the arm as it
is, then stepped back from the furniture, the current one, the standing poses near the target; at
the table, matched ones on another side of the table than the robot after the poses on its side) x
place yaws (``yaws``); with friction-held riders only bases where the hand moves at most
``RIDER_TRANSFER`` relative to the base, the yaw that keeps the wrist first (a round stack: at
every pose before any other yaw, :func:`place_yaws`); each IK-feasible
candidate is planned whole inside ``World.saved()``: drive (arm as it is, or tucked when the
lifted arm would sweep over the table), transfer above the place pose (during the drive where the
whole-body sweep is free: tamp.skills.alongside; one that is not runs into the lowering without
stopping where that is kept, and a ``lead`` lift into it: MotionPlanner.joined), lower, detach, open to the
widest free width, retreat back along the approach (in physics: the stack settles meanwhile), settle
for what is left of SETTLE_S, and (in the cabinet) transit home. The
drive (and its tuck) are the command's "carry" phase, the tuck home its "home" phase (a drive back
that follows tucks as it sets off instead: tamp.skills.alongside).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from robots.kinematics import rot_z, shoulder_distance, transform, wrap_angle, yaw_of
from tamp.grasps import APPROACH_DISTANCE, RELEASE_MIN_OPENING, RELEASE_OPENING
from tamp.motion.planning import IsValid, PlanningFailure
from tamp.skills.alongside import run_alongside
from tamp.skills.candidates import LIFT, REACH, base_candidates, lifted, side_of, unique
from tamp.skills.command import (
    KINEMATIC,
    PHYSICS,
    Command,
    Detach,
    Infeasible,
    Motion,
    Open,
    Settle,
)
from tamp.skills.drive import tuck
from tamp.skills.planner import SAMPLE_ATTEMPTS, MotionPlanner

SETTLE_S = 0.4  # s of physics after each release, the retreat's included
SETTLE_STEP = 1e-3  # s: a remainder shorter than this is not settled on its own
MATCHED_BACKOFFS = (0.0, 0.05, 0.10, 0.15, 0.20, 0.30)  # m: the matched base, then stepped back from the furniture
RIDER_TRANSFER = 0.6  # m: with riders on board, the farthest the hand may move relative to the base (its timing keeps them: MotionPlanner._rider_timed)
CARRY = "carry"
HOME = "home"  # the phase of the tuck after a place in the cabinet: a drive back that follows can run it instead
NEIGHBOUR_CLEARANCE = 0.008  # m a placed object keeps from other objects on the table or in the cabinet
CARRY_CLEARANCE = 0.015  # m a carried object keeps from the objects it passes (a 3-high stack lifted 10 cm
# swept a 10 cm mug off the table end with a touching-only check: generated scene n15 H4 seed 9427),
# on the carrying drives and, with riders on board, at and on the way to the pose above a cabinet place
# (8 mm above a place on the table) (a tray's transfer in physics pushed the mug in the next slot 22 mm:
# n15 H4 seed 9509)
LOWER_CLEARANCE = NEIGHBOUR_CLEARANCE - 0.002  # m on the way down with riders: the place pose keeps
# NEIGHBOUR_CLEARANCE, and a Cartesian line may stray 2 mm from the straight one between its waypoints
ARM_OUT_ATTEMPTS = 1  # sampling rounds for an arm-out carry that only has to beat a feasible tucked one
NEIGHBOUR = "a neighbour within"  # the reason a place candidate too close to another object is counted under


def place(world, mp: MotionPlanner, target: np.ndarray, support: str, surface: str, *, open_width: float,
          yaws: list[float], free_yaw: bool = False, max_bases: int | None = None,
          expected_xy: tuple[float, float] | None = None, label: str = "",
          lead: tuple[Motion, IsValid] | None = None, join: bool = True, turn_riders: bool = True,
          late_yaws: tuple[float, ...] = ()) -> Command | Infeasible:
    """Put the held object with its frame at ``target``'s position (4x4; yaw from ``yaws``).

    ``support``: what it will rest on (an object id, 'table' or 'cabinet'); ``surface``: where to
    stand ('table' or 'cabinet'); ``open_width``: the grasp's opening width (the release opens up
    to it, and at most RELEASE_OPENING past the holding width: :func:`release_width`). ``free_yaw`` (a round object): each base first tries the yaw that keeps the object as
    it is relative to the base (the wrist need not turn), then ``yaws``; with riders on board that
    yaw at every base first and ``yaws`` only after them (a rectangle: ``yaws`` nearest first,
    :func:`place_yaws`). ``max_bases``: try only the
    matched poses and the first ``max_bases - 1`` other standing poses (a look-ahead from a pick). ``lead``: (the kinematic lift that brought
    the held object to where the robot stands now, not yet run, its checker): the command starts
    with it, joined with the transfer and the lowering where that is kept (MotionPlanner.joined);
    ``join`` off: no joined motions (a look-ahead that only asks whether a place is feasible). The
    lift runs first and on its own when the place drives first. ``turn_riders`` off: a round stack with
    riders keeps its yaw only (a pick's first look-ahead: :func:`place_yaws`). ``late_yaws``: yaws
    tried at every pose only after all of the others (a cabinet slot's turns that reach into the
    neighbouring slots, tamp.execution.actions).
    """
    if world.grasp is None:
        raise RuntimeError("place(): nothing is held")
    g = world.grasp
    oid, riders = g.object_id, tuple(g.riders)
    tcp_to_obj = g.tcp_to_object
    mode = PHYSICS if riders else KINEMATIC
    why: Counter = Counter()
    where = label or f"on {support}"
    with world.saved():
        base0, arm0, width0 = world.robot_state()
        held = world.object_pose(oid)
        face = world.base_poses_near(target[:2, 3], surface)[0][2]
        turn = face - base0[2]
        c, s = np.cos(turn), np.sin(turn)
        rel = held[:2, 3] - base0[:2]
        matched = np.array([*(target[:2, 3] - np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]])), face])
        candidates = []
        back = np.array([-np.cos(face), -np.sin(face), 0.0])  # away from the furniture
        near_matched = [matched + d * back for d in MATCHED_BACKOFFS]  # the arm reaches out a little
        stay = [base0] if shoulder_distance(base0, target[:2, 3]) <= REACH else []  # no drive at all
        others = base_candidates(world, target[:2, 3], surface, base0)
        others = others if max_bases is None else others[:max(0, max_bases - 1)]
        bases = unique([*stay, *_table_order(world, near_matched, others, base0, surface)])
        tcp_now = np.linalg.inv(_base_frame(base0)) @ world.robot.tcp_transform()
        later, last = [], []
        for base in bases:
            keep = yaw_of(held) + base[2] - base0[2]
            first, then = place_yaws(yaws, keep, free_yaw, bool(riders))
            candidates += [(base, y) for y in first]
            later += [(base, y) for y in then] if turn_riders else []
            last += [(base, y) for y in place_yaws(list(late_yaws), keep, False, bool(riders))[0]]
        candidates += later + last
        base_ok = mp.checker("base", held_clearance=CARRY_CLEARANCE)  # the goal of the carrying drive
        above_gap = CARRY_CLEARANCE if surface == "cabinet" else NEIGHBOUR_CLEARANCE  # riders: see _plan
        carries: dict = {}  # standing pose -> its carry drive from here, for the other yaws placed from it
        for base, yaw in candidates:
            world.set_robot(base=base0, arm=arm0, gripper=width0)
            if not base_ok(base):
                why["base pose collides"] += 1
                continue
            obj = transform(rot_z(yaw), target[:3, 3])
            tcp = obj @ np.linalg.inv(tcp_to_obj)
            if riders:  # a long fast transfer flings friction-held riders off: keep the arm's move short
                shift = np.linalg.norm((np.linalg.inv(_base_frame(base)) @ lifted(tcp, LIFT))[:3, 3] - tcp_now[:3, 3])
                if shift > RIDER_TRANSFER:
                    why["riders: the arm would move too far"] += 1
                    continue
            world.set_robot(base=base)
            carry = mp.checker()
            q_pre = mp.ik(lifted(tcp, LIFT), [arm0], carry, attempts=3)
            if q_pre is None:
                why["above the place: no collision-free IK"] += 1
                continue
            if riders and _crowded(world, base, q_pre, above_gap):
                why[f"above the place: {NEIGHBOUR} {above_gap * 1000:.0f} mm"] += 1
                continue
            near = mp.checker(allowed=[(oid, support)])
            q_place = mp.ik(tcp, [q_pre], near, attempts=1)
            if q_place is None or np.abs(q_place - q_pre).max() > 1.0:
                why["place: no collision-free IK near the pose above"] += 1
                continue
            if support in ("table", "cabinet") and _crowded(world, base, q_place):
                why[f"place: {NEIGHBOUR} {NEIGHBOUR_CLEARANCE * 1000:.0f} mm"] += 1
                continue
            with world.saved():
                world.set_robot(base=base0, arm=arm0, gripper=width0)
                steps = _plan(world, mp, oid, support, base, q_pre, tcp, open_width, mode, why,
                              home=surface == "cabinet", above_gap=above_gap, carries=carries, lead=lead,
                              join=join)
            if steps is not None:
                return Command("place", (oid, *riders), tuple(steps), base=np.asarray(base, float),
                               place_pose=obj, support=support, expected_xy=expected_xy)
    return Infeasible("place", f"no base pose and yaw puts {oid} {where} with a feasible command",
                      (oid, *riders), tuple(sorted(why.items())))


def _plan(world, mp: MotionPlanner, oid: str, support: str, base, q_pre, tcp, open_width: float, mode: str,
          why: Counter, home: bool, above_gap: float, carries: dict, lead: tuple[Motion, IsValid] | None = None,
          join: bool = True) -> list | None:
    """The place's steps from the current state, or None (the reason counted in ``why``). ``home``:
    end with the arm tucked (a place in the cabinet, before the drive back); a place on the table
    leaves the arm where it retreated to, and the next skill tucks only if it drives. With riders
    (physics) the transfer keeps ``above_gap`` from other objects and the lowering line
    :data:`LOWER_CLEARANCE`. ``carries``: the carry drives already planned from this start, by
    standing pose (:func:`_known_carry`); ``lead``, ``join``: :func:`place`'s."""
    stage = "drive"
    try:
        steps = _known_carry(world, mp, oid, support, base, mode, carries)
        # in physics the loaded arm strays from the planned path by millimetres (more at a tray's
        # corners): keep the pose above's clearance on the transfer (the drives' 15 mm in the cabinet,
        # 8 mm on the table) and the placing's on the way down
        physics = mode == PHYSICS
        stage = "transfer"
        above = mp.checker(held_clearance=above_gap if physics else 0.0)
        transfer = mp.arm_to(q_pre, above, "transfer", f"above the place of {oid}", mode)
        steps = run_alongside(world, [*steps, transfer], held_clearance=CARRY_CLEARANCE)  # kinematic carries only
        stage = "lower"
        lower = mp.checker(allowed=[(oid, support)], held_clearance=LOWER_CLEARANCE if physics else 0.0)
        down = mp.arm_line(tcp, lower, "place", f"lower {oid} onto {support}", mode)
        head, head_valid = lead if lead is not None else (None, None)
        joined = lead_in = None
        if join and steps[-1] is transfer and not physics:  # not run during the drive: no stop above the place
            # the lift only where nothing (a carry) comes between it and the transfer
            first = len(steps) == 1 and head is not None
            lead_in = mp.joined(head, head_valid, transfer, above, down, lower, "place") if first else None
            joined = lead_in or mp.joined(None, None, transfer, above, down, lower, "place")
        steps[-1:] = [joined] if joined is not None else [steps[-1], down]
        if head is not None and lead_in is None:
            steps.insert(0, head)
        world.detach()
        steps.append(Detach(oid))
        width = release_width(world, oid, open_width)
        world.set_robot(gripper=width)
        steps.append(Open(width, f"release {oid}"))
        stage = "retreat"
        back = world.robot.tcp_transform() @ transform(None, (0.0, 0.0, -APPROACH_DISTANCE))
        retreat = mp.arm_line(back, mp.checker(allowed=[("robot", oid)]), "retreat", f"retreat from {oid}", PHYSICS)
        steps += [retreat, *settle_after(retreat.motion.trajectory.duration, oid)]
        if home:
            stage = "home"
            steps += tuck(world, mp, f"home after placing {oid}", phase=HOME)
    except PlanningFailure as exc:
        why[f"{stage}: {exc.reason}"] += 1
        return None
    return steps


def settle_after(retreat_s: float, oid: str) -> list[Settle]:
    """What is left of the settling after a release once the retreat (in physics: the released
    stack settles while the hand backs away, as on the robot) has run ``retreat_s``: a Settle for
    the rest of SETTLE_S, or none."""
    rest = SETTLE_S - retreat_s
    return [Settle(rest, f"settle {oid}")] if rest > SETTLE_STEP else []


def _known_carry(world, mp: MotionPlanner, oid: str, support: str, base, mode: str, carries: dict) -> list:
    """:func:`_carry_drive` to ``base``, planned once per standing pose of one place search: every
    place yaw tried from a pose starts with the same carry from the same start (a tray's cabinet
    place searches planned 30 carry drives to 7 standing poses, one per yaw tried: generated scene
    n15 H5 seed 10650). A failure is remembered too. Leaves the robot where the carry ends."""
    key = tuple(np.round(np.asarray(base, dtype=float), 9))
    if key not in carries:
        try:
            carries[key] = (_carry_drive(world, mp, oid, support, base, mode), world.robot.base_pose(),
                            world.robot.arm_q())
        except PlanningFailure as exc:
            carries[key] = exc
    known = carries[key]
    if isinstance(known, PlanningFailure):
        raise known.with_traceback(None)  # the same exception again: its traceback would grow per raise
    steps, end_base, end_arm = known
    world.set_robot(base=end_base, arm=end_arm)
    return list(steps)


def _carry_drive(world, mp: MotionPlanner, oid: str, support: str, base, mode: str) -> list:
    """The carry to ``base``; raises PlanningFailure. With the arm as it is along the straight line
    or a route round the table when one is free; else the faster of a sampled path with the arm as
    it is and (the object held by the fixed constraint) a tuck, then the straight line or a route,
    counting the tuck twice (the transfer back out costs about as much); else tucked and sampled.
    A lifted arm sweeps over the table's objects, and the sampled way round them can wind: a carry
    to the cabinet took 10.4 s arm out where tucked it took 6.6 s plus 2.2 s of tuck and transfer
    (generated scene n15 H5 seed 9818). When the tucked carry is feasible, the sampled arm-out one
    only has to beat it and gets one round of the sampling budget (:data:`ARM_OUT_ATTEMPTS`): a
    search that finds nothing cost 25-32 s of wall time with all three (a mug carried across the
    table, generated scenes n15 H5 seeds 10648 and 10650). Friction-held riders (physics) keep the
    arm as it is: a blended tuck slides them (12 mm seen)."""
    base0, arm0 = world.robot.base_pose(), world.robot.arm_q()
    label = f"carry {oid} {_to(support)}"

    def attempt(tucked: bool, sample: bool, rounds: int = SAMPLE_ATTEMPTS):
        """(steps, cost, end base, end arm), or the PlanningFailure; the robot is put back at the start."""
        try:
            steps = list(tuck(world, mp, f"tuck {oid} before carrying it", mode, CARRY)) if tucked else []
            m = mp.drive(base, mp.checker("base", held_clearance=CARRY_CLEARANCE),
                         f"{label} (arm tucked)" if tucked else label, mode, CARRY, sample=sample,
                         sample_attempts=rounds)
            steps += [m] if m is not None else []
            cost = sum(st.motion.trajectory.duration * (2 if st.group == "arm" else 1) for st in steps)
            return steps, cost, world.robot.base_pose(), world.robot.arm_q()
        except PlanningFailure as exc:
            return exc
        finally:
            world.set_robot(base=base0, arm=arm0)

    out = attempt(False, mode == PHYSICS)  # with riders the arm stays as it is, sampled if need be
    if isinstance(out, PlanningFailure) and mode != PHYSICS:
        tucked = attempt(True, False)
        arm_out = attempt(False, True, SAMPLE_ATTEMPTS if isinstance(tucked, PlanningFailure) else ARM_OUT_ATTEMPTS)
        options = [o for o in (arm_out, tucked) if not isinstance(o, PlanningFailure)]
        out = min(options, key=lambda o: o[1]) if options else attempt(True, True)
    if isinstance(out, PlanningFailure):
        raise out
    steps, _, end_base, end_arm = out
    world.set_robot(base=end_base, arm=end_arm)
    return steps


def _crowded(world, base, q_place, clearance: float = NEIGHBOUR_CLEARANCE) -> bool:
    """Would the held object (or a rider) stand within ``clearance`` of another object at arm
    configuration ``q_place`` (the place's, or the pose above it)? Grazing a neighbour on the way down drags it along in physics (a
    tray placed at 90 deg in its slot slid down a mug's side and pushed it 39 mm: generated scene
    n12 H4 seed 9102, where a touching-only check passed)."""
    from tamp.motion.world_adapter import world_checker

    with world.saved():
        world.set_robot(base=base, arm=q_place)
        return bool(world_checker(world, "arm", held_clearance=clearance).held_gaps())


def _base_frame(base) -> np.ndarray:
    from robots.kinematics import base_transform

    return base_transform(base)


def _to(support: str) -> str:
    return "to the cabinet" if support == "cabinet" else f"to {support}"


def place_yaws(yaws: list[float], keep: float, free_yaw: bool, riders: bool) -> tuple[list[float], list[float]]:
    """(yaws tried at a standing pose in turn, yaws tried there only after every pose's first ones):
    ``yaws`` nearest ``keep`` first (the yaw that keeps the held object as it is relative to the
    base), a round object (``free_yaw``) ``keep`` itself before them. With riders a round stack
    tries ``keep`` at every pose before any other yaw, whose wrist turn is timed so the riders stay
    (MotionPlanner._rider_timed): keeping the yaw only, a plate's stack could not be put in its
    cabinet slot from any pose and was unstacked rider by rider, 3 re-plans (generated n15 H4
    seed 10690, ``hrl``)."""
    def off(y: float) -> float:
        return abs(wrap_angle(y - keep))

    ordered = sorted(yaws, key=off)
    if free_yaw and riders:
        return [keep], [y for y in ordered if off(y) > 1e-9]
    return ([keep] if free_yaw else []) + ordered, []


def _table_order(world, matched: list[np.ndarray], others: list[np.ndarray], base0: np.ndarray,
                 surface: str) -> list[np.ndarray]:
    """The standing poses in the order a place tries them: the ``matched`` ones (the arm keeps its
    pose relative to the base) first, then ``others`` (tamp.skills.candidates.base_candidates:
    the robot's side of the table first, its stepped-back poses last); but at the table, matched
    poses on another side of the table than ``base0`` (a drive round it) only after the others on
    the robot's side, its stepped-back ones included (a cup whose support stood nearer the far
    side was carried 8.3 s round the table from a side that reached it: generated n15 H4 seed 10750)."""
    if surface != "table":
        return [*matched, *others]
    here = side_of(world, base0)
    on_side = [side_of(world, b) == here for b in matched]
    if all(on_side):
        return [*matched, *others]
    near = [b for b, ok in zip(matched, on_side, strict=True) if ok]
    far = [b for b, ok in zip(matched, on_side, strict=True) if not ok]
    return [*near, *[b for b in others if side_of(world, b) == here], *far, *others]


def release_width(world, oid: str, open_width: float) -> float:
    """The widest opening up to :data:`RELEASE_OPENING` past the holding width (and up to
    ``open_width``) at which the fingers touch nothing but ``oid``: the hand backs straight out
    along its approach, so the fingers need to clear the object, not to open as wide as they
    approached (the Franka Hand opens at 0.1 m/s: a 27 mm opening took 0.32 s)."""
    from tamp.motion.world_adapter import is_collision_free

    now = world.robot.gripper_width()
    widest = min(open_width, now + RELEASE_OPENING)
    widths = np.linspace(widest, min(now + RELEASE_MIN_OPENING, widest), 6)
    try:
        for width in widths:
            if is_collision_free(world, gripper=float(width), ignore=[oid]):
                return float(width)
    finally:
        world.set_robot(gripper=now)
    return float(widths[-1])
