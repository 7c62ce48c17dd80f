"""TaskPlan actions executed through the skills (tamp.skills): stack, grasp_stack, transport, place, return.

Every action first asks a skill for a complete command (planned inside ``World.saved()``), then
executes it (tamp.execution.motion_steps) and runs its physics checks:

- ``stack b on a``: pick b (only with a grasp from which a feasible place on a follows), then the
  place on a, planned again from the real state (b's measured pose in the hand) at the end of the
  pick's lift before the lift runs (a kinematic replay ends in exactly that state), so the command
  starts with the lift and runs it into the transfer and the lowering without stopping where that is kept;
- ``grasp_stack a``: pick a with its riders (friction-held) where a feasible place in its slot follows;
- ``transport``: the place-in-slot command, planned from the real state; its carry phase (the drive)
  is executed here, the rest is the plan's next action, ``place``;
- ``return``: drive back to the table: where possible, the next action's pick is planned from the
  cabinet and its reach phase (drive to its standing pose, transit to the pre-grasp) run here, and
  that command is handed to the next action (no drive to a pose facing the object and then another);
  else to a pose facing the next object to pick.

A skill that finds no command raises :class:`SkillFailure` before anything moved (or, for a place,
with the object still held); the task layer (tamp.execution.feedback) answers it.
Remedial actions the task layer asks for: :meth:`ActionExecutor.put_back`, :meth:`ActionExecutor.unstack`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from robots.kinematics import yaw_of
from scenes.footprints import turned_box_extent
from scenes.layout_sim import GAP, footprint_box
from tamp.catalogue import CATALOGUE
from tamp.execution.checks import rest_record, rider_poses, stack_intact_records
from tamp.execution.motion_steps import ExecutionError, StepRunner
from tamp.execution.report import CheckRecord
from tamp.grasps import place_on_object, place_on_surface
from tamp.motion.planning import IsValid
from tamp.skills import Command, Infeasible, MotionPlanner, drive, pick, place
from tamp.skills.candidates import aligned_yaws, base_candidates, shared_bases, side_of
from tamp.skills.command import KINEMATIC, Motion
from tamp.skills.pick import REACH, failed_a_look_ahead, lift_checker
from tamp.skills.place import CARRY, HOME, NEIGHBOUR, NEIGHBOUR_CLEARANCE
from tamp.task_plan import Action

MAIN = "main"

ROUND = ("disc", "bowl", "pot", "cup", "lid")
# m off a slot's centre a place is tried at when a neighbour is too close to the centre (the final
# rest check allows 10 mm, scenes.world_physics.CENTRE_TOL; lids next to wide stacks were given up, seed 9429)
SLOT_SHIFTS = ((0.0, 0.0), *((s * d, 0.0) for d in (0.004, 0.008) for s in (1, -1)),
               *((0.0, s * d) for d in (0.004, 0.008) for s in (1, -1)))
LOOK_AHEAD_BASES = 4  # standing poses a pick's look-ahead place tries (the place itself tries all)


def stays_in_slot(category: str, yaw: float) -> bool:
    """Whether a rectangle of ``category`` turned to ``yaw`` stays within its slot's share of the
    cabinet top: its footprint at yaw 0 (as the slots are packed, scenes.layout_sim) grown on each
    side by half the packing gap less half the place clearance. A towel put turned by 90 deg reached
    the plate slot in front of it, and both plates then went to other slots and the pot after them
    (generated n8 H3 seed 10853, 4 re-plans)."""
    box = footprint_box(category)
    x0, y0, x1, y1 = turned_box_extent(box, yaw)
    spill = (GAP - NEIGHBOUR_CLEARANCE) / 2 + 1e-9
    return x0 >= box[0] - spill and y0 >= box[1] - spill and x1 <= box[2] + spill and y1 <= box[3] + spill


class SkillFailure(Exception):
    """A skill found no command: ``kind`` (the action), the :class:`Infeasible`, whether an object is held."""

    def __init__(self, kind: str, infeasible: Infeasible, holding: bool = False):
        super().__init__(f"{kind}: {infeasible.message()}")
        self.kind, self.infeasible, self.holding = kind, infeasible, holding


class ActionExecutor:
    """Executes actions on one world with the skills; ``slots`` maps a stack's bottom to its slot centre."""

    def __init__(self, world, planner: MotionPlanner, steps: StepRunner):
        self.world, self.mp, self.steps = world, planner, steps
        self.origin = {oid: world.object_pose(oid) for oid in world.objects}  # where each object stood
        self.open_width = 0.08  # the held object's grasp opening
        self.held_grasp = ""  # the name of the grasp the last pick took
        self.avoid: dict[str, set[str]] = {}  # object -> grasps not to pick it with again (the task layer's)

    # --- place targets ------------------------------------------------------------------------
    def _yaws(self, oid: str, reference: float) -> tuple[list[float], bool]:
        """Place yaws: rectangles aligned with the support (4), round objects 8 and free."""
        if CATALOGUE[self.world.category(oid)].shape in ROUND:
            return aligned_yaws(reference, 8), True
        return aligned_yaws(reference, 4), False

    def place_on(self, oid: str, below: str, max_bases: int | None = None,
                 lead: tuple[Motion, IsValid] | None = None, join: bool = True) -> Command | Infeasible:
        """The command putting the held ``oid`` centred on ``below`` (from the state now; ``lead``,
        ``join``: tamp.skills.place.place's)."""
        w = self.world
        lower = w.object_pose(below)
        target = place_on_object(lower, w.rest_height(w.category(below), w.category(oid)))
        yaws, free = self._yaws(oid, yaw_of(lower))
        return place(w, self.mp, target, below, "table", open_width=self.open_width, yaws=yaws, free_yaw=free,
                     max_bases=max_bases, lead=lead, join=join)

    def place_in_slot(self, bottom: str, xy, max_bases: int | None = None, join: bool = True,
                      turn_riders: bool = True) -> Command | Infeasible:
        """The command putting the held stack of ``bottom`` in the cabinet slot centred at ``xy``;
        when a neighbour stands within the place's clearance of the centre (a stack in the next slot
        wider than its bottom), a few millimetres off the centre (:data:`SLOT_SHIFTS`). ``join``,
        ``turn_riders``: tamp.skills.place.place's."""
        w = self.world
        yaws, free = self._yaws(bottom, 0.0)
        late = () if free else tuple(y for y in yaws if not stays_in_slot(w.category(bottom), y))
        first = None
        for dx, dy in SLOT_SHIFTS:
            target = place_on_surface(float(xy[0]) + dx, float(xy[1]) + dy, w.layout.cabinet.height)
            cmd = place(w, self.mp, target, "cabinet", "cabinet", open_width=self.open_width,
                        yaws=[y for y in yaws if y not in late], free_yaw=free, max_bases=max_bases,
                        expected_xy=(float(xy[0]), float(xy[1])), label="in its cabinet slot", join=join,
                        turn_riders=turn_riders, late_yaws=late)
            first = cmd if first is None else first
            if cmd or not any(NEIGHBOUR in reason for reason, _ in cmd.counts):
                return cmd if cmd else first
        return first

    def place_back(self, oid: str, join: bool = True) -> Command | Infeasible:
        """The command putting the held ``oid`` back where it stood at the start of the run
        (``join``: tamp.skills.place.place's)."""
        o = self.origin[oid]
        target = place_on_surface(o[0, 3], o[1, 3], self.world.layout.table.height)
        yaws = [yaw_of(o), *aligned_yaws(yaw_of(o), 4)[1:]]
        return place(self.world, self.mp, target, "table", "table", open_width=self.open_width, yaws=yaws,
                     label="back on the table", join=join)

    # --- running commands ---------------------------------------------------------------------
    def _plan_pick(self, oid: str, riders=(), support: str = "table", then=None, bases=None) -> Command | Infeasible:
        avoid = self.avoid.get(oid)
        return pick(self.world, self.mp, oid, riders=tuple(riders), support=support, then=then, bases=bases,
                    grasp_filter=(lambda g: g.name not in avoid) if avoid else None)

    def _pick(self, kind: str, oid: str, riders=(), support: str = "table", then=None, bases=None,
              reached: Command | None = None, hold_lift: bool = False) -> tuple[Command, Motion | None]:
        """Plan and execute a pick; ``reached``: a pick of ``oid`` whose reach phase already ran (the
        drive back to the table ran it), of which only the rest is executed. Returns the command
        and, with ``hold_lift``, the kinematic lift that ends it, not run (the place that follows
        starts with it), else None."""
        if reached is not None:
            cmd, phase = reached, MAIN
        else:
            cmd, phase = self._plan_pick(oid, riders, support, then, bases), None
            if not cmd:
                raise SkillFailure(kind, cmd)
        last = cmd.steps[-1]
        lift = last if hold_lift and isinstance(last, Motion) and last.group == "arm" and last.mode == KINEMATIC \
            and last.phase == MAIN else None
        self.steps.execute(replace(cmd, steps=cmd.steps[:-1]) if lift is not None else cmd, phase)
        self.open_width, self.held_grasp = cmd.grasp.width, cmd.grasp.name
        return cmd, lift

    def _put_down(self, cmd: Command, phase: str | tuple[str, ...] | None = None) -> list[CheckRecord]:
        """Execute a place command (or its non-carry part) and check the rest of everything released."""
        w = self.world
        chain = list(cmd.objects)
        self.steps.execute(cmd, phase)
        released = self.steps.released
        checks = [rest_record(w, chain[0], cmd.support, placed=cmd.place_pose, expected_xy=cmd.expected_xy)]
        for below, up in zip(chain, chain[1:], strict=False):
            checks.append(rest_record(w, up, below, placed=released.get(up)))
        return checks

    # --- the task plan's actions --------------------------------------------------------------
    def _stack_pick(self, action: Action, near=None) -> Command | Infeasible:
        """The pick a stack action starts with, planned from the state now; standing poses ordered
        by the driving they cost from ``near`` (default: where the base stands); from the place's
        side of the table where that is faster (:meth:`_faster_from_the_place_side`)."""
        oid, below = action.objects[0], action.target
        w = self.world
        near = w.robot.base_pose() if near is None else near
        bases = shared_bases(w, w.object_pose(oid)[:2, 3], w.object_pose(below)[:2, 3], near)
        places: list[Command | Infeasible] = []  # the look-ahead places, the last one the returned pick's

        def then() -> Command | Infeasible:
            places.append(self.place_on(oid, below, LOOK_AHEAD_BASES, join=False))
            return places[-1]

        cmd = self._plan_pick(oid, then=then, bases=bases)
        return self._faster_from_the_place_side(oid, cmd, places, then, bases) if cmd else cmd

    def _faster_from_the_place_side(self, oid: str, cmd: Command, places: list, then, bases) -> Command:
        """``cmd``, or the first feasible pick of ``oid`` from ``bases`` on the side of the table
        where its look-ahead place (``places[-1]``: pick() calls ``then`` just before it plans the
        pick it returns) stands, when that side is not the pick's (the carry would go round the
        table) and that pick's planned time and its look-ahead place's are less. (A grasp_stack's
        pick is not re-planned so: on n15 H4 seed 10675 driving round the table unloaded to pick a
        stack from the cabinet's side took 1.9-3.3 s longer than carrying it round.)"""
        w = self.world
        side = side_of(w, places[-1].base)
        if side == side_of(w, cmd.base):
            return cmd
        first_s = cmd.duration_s + places[-1].duration_s
        other = self._plan_pick(oid, then=then, bases=[b for b in bases if side_of(w, b) == side])
        return other if other and other.duration_s + places[-1].duration_s < first_s else cmd

    def _start_pick(self, action: Action, xy=None, near=None) -> Command | Infeasible:
        """Plan the pick a stack or grasp_stack action (its slot at ``xy``) starts with, standing poses
        ordered from ``near`` (default: where the base stands), and run its reach phase if feasible."""
        cmd = self._stack_pick(action, near) if action.kind == "stack" else self._grasp_stack_pick(action, xy, near)
        if cmd:
            self.steps.execute(cmd, REACH)
        return cmd

    def stack(self, action: Action, reached: Command | None = None) -> list[CheckRecord]:
        """Pick ``b`` (the rest of ``reached`` when the drive back ran its reach phase) and put it on ``a``."""
        oid, below = action.objects[0], action.target
        reached = self._start_pick(action) if reached is None else reached
        if not reached:
            raise SkillFailure("stack", reached)
        picked, lift = self._pick("stack", oid, reached=reached, hold_lift=True)
        w = self.world
        if lift is None:
            cmd = self.place_on(oid, below)  # from the measured grasp
        else:  # planned from the lift's end, starting with the lift (joined with the transfer where kept)
            lifting = lift_checker(self.mp, oid, picked.support)
            with w.saved():
                w.set_robot(arm=lift.motion.trajectory.q[-1])
                cmd = self.place_on(oid, below, lead=(lift, lifting))
        if not cmd:
            if lift is not None:
                self.steps.play(lift)
            raise SkillFailure("stack", cmd, holding=True)
        return self._put_down(cmd)

    def _grasp_stack_pick(self, action: Action, xy, near=None) -> Command | Infeasible:
        """The pick a grasp_stack action starts with (its slot at ``xy``), planned from the state now,
        standing poses nearest ``near`` (default: where the base stands) first. A round stack's
        look-ahead keeps its yaw first; only where no grasp then has a feasible place is the pick
        planned again with the turned yaws (tamp.skills.place.place_yaws): taking the first grasp
        whose place must turn the wrist, timed slowly for the riders, cost 0.4-0.9 s a stack where a
        later grasp kept the yaw (generated n15 H5 seed 10692, `hrl`)."""
        bottom, riders = action.objects[0], list(action.objects[1:])
        w = self.world
        near = w.robot.base_pose() if near is None else near
        bases = base_candidates(w, w.object_pose(bottom)[:2, 3], "table", near)

        def planned(turn: bool) -> Command | Infeasible:
            return self._plan_pick(bottom, riders, bases=bases, then=lambda: self.place_in_slot(
                bottom, xy, LOOK_AHEAD_BASES, join=False, turn_riders=turn))

        cmd = planned(False)
        if cmd or not riders or not self._yaws(bottom, 0.0)[1] or not failed_a_look_ahead(cmd):
            return cmd
        return planned(True)

    def grasp_stack(self, action: Action, xy, reached: Command | None = None) -> list[CheckRecord]:
        """Pick the stack on ``a`` (the rest of ``reached`` when the drive back ran its reach phase)."""
        w = self.world
        bottom, riders = action.objects[0], list(action.objects[1:])
        if riders:
            w.attach(bottom, riders=None)  # what rests on the bottom object now, found from contacts
            found = set(w.grasp.riders)
            w.detach()
            if found != set(riders):
                raise ExecutionError("grasp_stack", bottom, f"the stack on {bottom} is {sorted(found)}, "
                                     f"the plan expects {sorted(riders)}")
        reached = self._start_pick(action, xy) if reached is None else reached
        if not reached:
            raise SkillFailure("grasp_stack", reached)
        self._pick("grasp_stack", bottom, riders, reached=reached)
        return stack_intact_records(w, rider_poses(w), "the lift") if riders else []

    def transport(self, action: Action, xy) -> tuple[list[CheckRecord], Command]:
        """Plan the place in the slot at ``xy`` and execute its carry phase; returns the command."""
        w = self.world
        bottom = action.objects[0]
        cmd = self.place_in_slot(bottom, xy)
        if not cmd:
            raise SkillFailure("transport", cmd, holding=True)
        before = rider_poses(w)
        self.steps.execute(cmd, CARRY)
        if not w.grasp.riders:
            return [], cmd
        self.steps.settle(0.2, "settle after transport")
        return stack_intact_records(w, before, "transport"), cmd

    def place(self, cmd: Command, tuck_home: bool = True) -> list[CheckRecord]:
        """The rest of the transport's place command: transfer (unless it ran during the carry),
        lower, release, retreat while the stack settles (and the rest of the settling), and
        (``tuck_home``) home; without it the arm stays out
        for the drive back to tuck on its way."""
        return self._put_down(cmd, (MAIN, HOME) if tuck_home else MAIN)

    def go_back_to_pick(self, action: Action, xy=None) -> Command | None:
        """Drive back to the table as the start of ``action``'s pick (a stack, or a grasp_stack
        with its slot at ``xy``): that pick is planned from here and its reach phase (drive to its
        standing pose with the arm on its way to the pre-grasp) executed; returns the command for
        ``action`` to finish, or None (nothing moved) when no such pick is feasible from here."""
        cmd = self._start_pick(action, xy, self._return_goals(action.objects[0])[0])  # as a plain drive back would stop
        return cmd if cmd else None

    def _return_goals(self, upcoming: str | None) -> list[np.ndarray]:
        """Where a drive back stops: facing ``upcoming`` from the cabinet's side of the table (up to
        three poses), then the robot's start pose."""
        w = self.world
        goals = []
        if upcoming is not None:
            table_y = w.layout.table.center[1]
            toward = np.sign(w.layout.cabinet.center[1] - table_y)
            poses = w.base_poses_near(w.object_pose(upcoming)[:2, 3], "table")
            goals = sorted(poses, key=lambda p: 0 if np.sign(p[1] - table_y) == toward and
                           abs(p[0] - w.layout.table.center[0]) <= w.layout.table.size[0] / 2 else 1)[:3]
        return [*goals, np.asarray(w.layout.robot_start, dtype=float)]

    def go_back(self, upcoming: str | None) -> list[CheckRecord]:
        """Drive back to the table: facing ``upcoming`` (the next object the plan picks) from the
        cabinet's side of the table when that pose is free, else to the robot's start pose."""
        w = self.world
        goals = self._return_goals(upcoming)
        last = None
        for goal in goals:
            cmd = drive(w, self.mp, goal, "return to the table")
            if cmd:
                self.steps.execute(cmd)
                return []
            last = cmd
        raise ExecutionError("return", "", last.message())

    # --- remedies the task layer asks for -----------------------------------------------------
    def put_back(self, oid: str) -> list[CheckRecord]:
        """Put the held ``oid`` (and nothing else) back where it stood."""
        cmd = self.place_back(oid)
        if not cmd:
            raise ExecutionError("put back", oid, cmd.message())
        return self._put_down(cmd)

    def unstack(self, top: str, below: str) -> list[CheckRecord]:
        """Take ``top`` off ``below`` and put it back where it stood at the start."""
        self._pick("unstack", top, support=below, then=lambda: self.place_back(top, join=False))
        return self.put_back(top)

    def can_pick(self, oid: str) -> Command | Infeasible:
        """Is ``oid`` pickable at all (any base pose and grasp, nothing required after)?"""
        return pick(self.world, self.mp, oid)
