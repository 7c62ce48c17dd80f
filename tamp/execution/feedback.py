"""The task layer's loop: execute the TaskPlan and answer every skill failure with a new plan.

Actions run in order (tamp.execution.actions). When a skill finds no command
(:class:`tamp.execution.actions.SkillFailure`) the plan for what is left is remade instead of
stopping, and the answer is recorded (:class:`tamp.execution.report.Replan`, with the executed
time its extra motions took):

- ``stack b on a`` fails: b goes back where it stood if it was already picked; if b can be picked
  at all, the edge a > b is *forbidden* and everything left is regrouped with the same method
  (a stack already built below a is delivered as it is); if b cannot be picked now, b is
  *deferred* (the others go first: a neighbour may be in the way) and retried at the end;
- ``grasp_stack`` fails: first *another slot* (the place after the grasp may be what fails), then
  *unstack* the top rider (put back where it stood, its edge forbidden, and so are the edges to
  every object of its category: the stack stands where its bottom stood, so one shaped alike would
  block the grasp again; regrouped later), down to the bottom alone, which is deferred like b;
- ``transport`` fails (no place in the slot from the real state): another slot; when no free slot
  takes the held stack, it is put back where its bottom stood, the grasp it was held with is not
  used for it again, and its top rider is taken off (edge forbidden, the rest delivered as it is,
  the others regrouped); a lone object is picked again with another grasp (*regrasp*, at most
  :data:`REGRASPS` times), then given up;
- an object that still cannot be picked when retried is *given up*: the run delivers everything
  else, and the report names it and why (the run is not a success).
Objects an action does not handle are watched (``bystander`` check records, which do not fail the
action): one knocked away is named with that record if it cannot be picked later.
A failed physics check is answered too: a ``stack`` whose object did not come to rest on its support
is recovered (the object left where it fell if it stands on the table, else taken off and put back;
the edge forbidden, the rest regrouped); a failed check on a stack already held or in its slot
stays a failure of the run, which goes on delivering the rest. Execution errors (a physics event
that did not happen as planned: fingers closing on nothing, a stack that is not the plan's) stop the run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from robots.kinematics import yaw_of
from tamp.execution.actions import ActionExecutor, SkillFailure
from tamp.execution.checks import bystander_records
from tamp.execution.motion_steps import ExecutionError
from tamp.execution.replanning import SlotBook, finishing_actions, regroup
from tamp.execution.report import ActionRecord, CheckRecord, Failure, Replan
from tamp.skills import Command, Infeasible
from tamp.skills.place import HOME
from tamp.task_plan import Action

SLOT_TRIES = 3  # alternative slots tried when a stack's place in its slot is infeasible
REGRASPS = 2  # new grasps an object gets after no slot took the one it was held with, before it is given up


@dataclass
class RunState:
    """What the loop has done so far (returned to the runner for the report)."""

    records: list[ActionRecord] = field(default_factory=list)
    replans: list[Replan] = field(default_factory=list)
    failures: list[Failure] = field(default_factory=list)
    delivered: list[tuple[str, ...]] = field(default_factory=list)
    slot_xy: dict[str, tuple[float, float]] = field(default_factory=dict)  # delivered bottom -> slot centre
    given_up: list[str] = field(default_factory=list)
    stopped: bool = False


class FeedbackLoop:
    """Runs a TaskPlan on an :class:`ActionExecutor` and re-plans on skill failures (module docstring)."""

    def __init__(self, scene, relations, method: str, seed: int, executor: ActionExecutor, progress=None):
        self.scene, self.relations, self.method, self.seed = scene, relations, method, seed
        self.ex, self.world, self.steps = executor, executor.world, executor.steps
        from tamp.catalogue import CATALOGUE

        w = executor.world
        sizes = {o: CATALOGUE[w.category(o)].footprint for o in w.objects if w.category(o) in CATALOGUE}
        self.slots = SlotBook(dict(w.layout.slots), sizes)
        self.forbidden: set[tuple[str, str]] = set()
        self.deferred: set[str] = set()
        self.retried: set[str] = set()
        self.state = RunState()
        self.progress = progress
        self.group_base = 0
        self.knocked: dict[str, str] = {}  # object -> how an action that did not handle it knocked it away

    # --- helpers ------------------------------------------------------------------------------
    def _poses(self, ids) -> dict[str, tuple[float, float, float]]:
        out = {}
        for i in ids:
            p = self.world.object_pose(i)
            out[i] = (float(p[0, 3]), float(p[1, 3]), yaw_of(p))
        return out

    def _left(self, exclude=()) -> list[str]:
        """Objects still to deliver (scene order), without the deferred, the given-up and ``exclude``."""
        done = {o for g in self.state.delivered for o in g} | set(self.state.given_up) | self.deferred | set(exclude)
        return [o for o in self.scene.ids if o not in done]

    def _replan(self, ids: list[str], first_group: int) -> list[Action]:
        if not ids:
            return []
        plan, tp = regroup(self.scene, self.relations, ids, self._poses(ids), self.forbidden, self.method, self.seed)
        from dataclasses import replace

        return [replace(a, group=a.group + first_group) for a in tp.actions]

    def _record(self, index: int, action: Action, start: float, ok: bool, checks=(), replanned=False) -> ActionRecord:
        rec = ActionRecord(index, action.kind, action.group, action.objects, action.target, action.planned_s,
                           self.steps.clock - start, ok, tuple(self.steps.take_steps()), tuple(checks),
                           replanned=replanned)
        self.state.records.append(rec)
        return rec

    def _remedy(self, kind: str, objects, target: str, run) -> float:
        """Execute a remedial action (put back, unstack) as its own record; its executed time."""
        start = self.steps.clock
        action = Action(kind, -1, tuple(objects), target, 0.0)
        before = self.world.object_poses()
        checks = run()
        ok = all(c.ok for c in checks)
        index = len(self.state.records)
        self._record(index, action, start, ok, [*checks, *self._bystanders(before, action, index)])
        if not ok:
            bad = next(c for c in checks if not c.ok)
            raise ExecutionError(f"{kind} {bad.kind} check", bad.object_id, "; ".join(bad.reasons) or "check failed")
        return self.steps.clock - start

    def _note(self, action_index: int, trigger: str, objects, reason: str, remedy: str, detail: str, cost: float = 0.0):
        self.state.replans.append(Replan(action_index, trigger, tuple(objects), reason, remedy, detail, float(cost)))

    def _give_up(self, oid: str, reason: str, index: int, kind: str) -> None:
        self.state.given_up.append(oid)
        self.deferred.discard(oid)
        self.state.failures.append(Failure(index, kind, oid, "given up", reason))

    # --- the loop -----------------------------------------------------------------------------
    def run(self, actions: list[Action]) -> RunState:
        queue = list(actions)
        carry = None  # the place command the last transport started
        reached = None  # (slot key or None, the pick command) whose reach phase the last return ran
        while queue or self.deferred:
            if not queue:  # everything else is delivered: retry what was deferred
                retry = sorted(self.deferred)
                self.retried |= set(retry)
                self.deferred.clear()
                queue = self._replan(retry, self.group_base)
                continue
            action = queue.pop(0)
            index = len(self.state.records)
            start = self.steps.clock
            before = self.world.object_poses()
            if self.progress is not None:
                self.progress(action)
            try:
                if action.kind == "stack":
                    checks = self.ex.stack(action, reached[1] if reached else None)
                elif action.kind == "grasp_stack":
                    checks = self._grasp_stack(action, index, self._reserved(queue), reached)
                elif action.kind == "transport":
                    checks, carry = self._transport(action, index, self._reserved(queue))
                elif action.kind == "place":
                    checks = self.ex.place(carry, tuck_home=not (queue and queue[0].kind == "return"))
                    bottom = action.objects[0]
                    key = self.slots.assigned.get(bottom, bottom)
                    self.slots.take(bottom, key)
                    self.state.delivered.append(tuple(action.objects))
                    self.state.slot_xy[bottom] = tuple(self.slots.slots[key])
                    self.group_base = max(self.group_base, action.group + 1)
                else:
                    reached = self._go_back(queue, carry)
                    checks = []
                if action.kind != "return":
                    reached = None
            except SkillFailure as f:
                reached = None
                self._record(index, action, start, False, self._bystanders(before, action, index), replanned=True)
                try:
                    queue = self._answer(f, action, queue, index)
                except SkillFailure as g:  # a remedy's own skill found nothing
                    return self._stop(Failure(len(self.state.records), g.kind, g.infeasible.objects[0], g.kind,
                                              g.infeasible.message()), queue)
                except ExecutionError as exc:
                    return self._stop(Failure(len(self.state.records), action.kind, exc.object_id or action.objects[0],
                                              exc.stage, exc.reason), queue)
                continue
            except ExecutionError as exc:
                reached = None
                self._record(index, action, start, False)
                return self._stop(Failure(index, action.kind, exc.object_id or (action.objects[0] if action.objects else ""),
                                          exc.stage, exc.reason), queue)
            ok = all(c.ok for c in checks)
            checks = list(checks) + self._bystanders(before, action, index)
            if ok:
                self._record(index, action, start, ok, checks)
                continue
            bad = next(c for c in checks if not c.ok and c.kind != "bystander")
            failure = Failure(index, action.kind, bad.object_id, f"{bad.kind} check", "; ".join(bad.reasons) or "check failed")
            if action.kind == "stack":  # the object is not where it was put: take it back, forbid the edge, regroup
                self._record(index, action, start, False, checks, replanned=True)
                try:
                    queue = self._recover_stack(action, failure, queue, index)
                except (SkillFailure, ExecutionError) as exc:
                    return self._stop(failure if isinstance(exc, SkillFailure) else
                                      Failure(len(self.state.records), action.kind, exc.object_id or bad.object_id,
                                              exc.stage, exc.reason), queue)
                continue
            self._record(index, action, start, False, checks)
            if action.kind in ("grasp_stack", "transport", "place"):
                # a stack already in the hand or in its slot: the failure stands (the run is not a
                # success) but the rest of the scene is still delivered; the final checks judge it
                self.state.failures.append(failure)
                continue
            return self._stop(failure, queue)
        return self.state

    def _bystanders(self, before, action: Action, index: int) -> list[CheckRecord]:
        """Records of the objects ``action`` moved without handling them; the first knock of each
        object still to deliver is remembered (named if it cannot be picked later)."""
        what = f"action {index} ({' '.join([action.kind, *action.objects[:1]])})"
        records = bystander_records(self.world, before, {*action.objects, action.target}, what)
        for c in records:
            if not c.ok and c.object_id not in self.state.given_up:
                self.knocked.setdefault(c.object_id, c.reasons[0])
        return records

    def _stop(self, failure: Failure, queue: list[Action]) -> RunState:
        """End the run at ``failure``: the actions left are recorded as not executed."""
        self.state.failures.append(failure)
        self.state.stopped = True
        for rest in queue:
            self.state.records.append(ActionRecord(len(self.state.records), rest.kind, rest.group, rest.objects,
                                                   rest.target, rest.planned_s, 0.0, False, executed=False))
        return self.state

    # --- actions with slot choices -------------------------------------------------------------
    def _reserved(self, queue: list[Action]) -> set[str]:
        """The slots of the bottoms the plan still delivers."""
        return {a.objects[0] for a in queue if a.kind == "grasp_stack"}

    def _slot_note(self, index: int, trigger: str, action: Action, key: str, last: SkillFailure | None) -> None:
        bottom = action.objects[0]
        if key == self.slots.assigned.get(bottom, bottom):
            return
        why = last.infeasible.message() if last is not None else f"slot_{bottom} is taken"
        self._note(index, trigger, action.objects, why, "another_slot", f"slot_{key} instead of slot_{bottom}")

    def _go_back(self, queue: list[Action], placed: Command | None) -> tuple[str | None, Command] | None:
        """The return: as the start of the next action's pick when that is a stack or grasp_stack
        (for a grasp_stack, with the look-ahead to its first slot choice) and feasible from here;
        else a drive facing the next object to pick; if no drive is found with the arm where the
        place left it, after the tuck home that ``placed`` (the last place command) planned.
        Returns (slot key, command) of a started pick."""
        nxt = queue[0] if queue else None
        if nxt is not None and nxt.kind in ("stack", "grasp_stack"):
            key = None
            if nxt.kind == "grasp_stack":
                keys = self.slots.choices(nxt.objects[0], 1, self._reserved(queue[1:]))  # as _grasp_stack will
                key = keys[0] if keys else None
            if nxt.kind == "stack" or key is not None:
                cmd = self.ex.go_back_to_pick(nxt, None if key is None else self.slots.slots[key])
                if cmd is not None:
                    return key, cmd
        upcoming = next((b.objects[0] for b in queue if b.kind in ("stack", "grasp_stack")), None)
        try:
            self.ex.go_back(upcoming)
        except ExecutionError:
            if placed is None or not placed.phase(HOME):
                raise
            self.steps.execute(placed, HOME)  # the place's own tuck home, feasible when it was planned
            self.ex.go_back(upcoming)
        return None

    def _grasp_stack(self, action: Action, index: int, reserved: set[str],
                     reached: tuple[str | None, Command] | None = None) -> list[CheckRecord]:
        """The grasp_stack, trying slots in turn (the one a return's started pick looked ahead to first)."""
        bottom = action.objects[0]
        last = None
        for key in self.slots.choices(bottom, 1 + SLOT_TRIES, reserved):
            try:
                started = reached[1] if reached is not None and reached[0] == key else None
                checks = self.ex.grasp_stack(action, self.slots.slots[key], started)
            except SkillFailure as f:
                last = f
                continue
            self._slot_note(index, "grasp_stack", action, key, last)
            self.slots.assigned[bottom] = key
            return checks
        if last is None:
            raise SkillFailure("grasp_stack", Infeasible("pick", "no free cabinet slot is left", action.objects))
        raise last

    def _transport(self, action: Action, index: int, reserved: set[str]):
        bottom = action.objects[0]
        last = None
        for key in self.slots.choices(bottom, None, reserved):
            try:
                checks, cmd = self.ex.transport(action, self.slots.slots[key])
            except SkillFailure as f:
                last = f
                continue
            self._slot_note(index, "transport", action, key, last)
            self.slots.assigned[bottom] = key
            return checks, cmd
        if last is None:
            raise SkillFailure("transport", Infeasible("place", "no free cabinet slot is left", action.objects), True)
        raise last

    # --- answers ------------------------------------------------------------------------------
    def _group_of(self, action: Action, queue: list[Action]) -> tuple[str, ...]:
        return next(a.objects for a in queue if a.kind == "grasp_stack" and a.group == action.group)

    def _answer(self, f: SkillFailure, action: Action, queue: list[Action], index: int) -> list[Action]:
        if action.kind == "stack":
            return self._answer_stack(f, action, queue, index)
        if action.kind == "grasp_stack":
            return self._answer_grasp_stack(f, action, queue, index)
        return self._answer_transport(f, action, index)

    def _answer_transport(self, f: SkillFailure, action: Action, index: int) -> list[Action]:
        """No free slot takes the held stack (from where it was lifted): it is put back where its
        bottom stood and the grasp it was held with is not used for it again; then, as for a
        ``grasp_stack`` failure, its top rider is taken off (its edge forbidden, the rest delivered as
        it is and the others regrouped), or a lone object is regrouped to be picked again (given up
        after :data:`REGRASPS` new grasps)."""
        bottom, riders = action.objects[0], list(action.objects[1:])
        grasp = self.ex.held_grasp
        try:
            cost = self._remedy("put_back", action.objects, "table", lambda: self.ex.put_back(bottom))
        except ExecutionError as exc:
            raise ExecutionError(action.kind, bottom, f"no free cabinet slot can take it "
                                 f"({f.infeasible.message()}) and it cannot be put back: {exc.reason}") from None
        # the pick's look-ahead found a place in the slot for the planned grasp; the grasp as it
        # closed in physics left the object a little otherwise in the hand: pick it with another one
        avoid = self.ex.avoid.setdefault(bottom, set())
        avoid.add(grasp)
        if not riders:
            if len(avoid) <= REGRASPS:
                return self._regroup_after(f, action, index, (), "regrasp",
                                           f"{bottom} put back on the table, to be picked again without grasp "
                                           f"{grasp}", cost)
            self._give_up(bottom, f"it can be picked but no free cabinet slot can take it: {f.infeasible.message()}",
                          index, "transport")
            return self._regroup_after(f, action, index, (bottom,), "give_up",
                                       f"{bottom} put back on the table and given up (no slot with any of "
                                       f"{len(avoid)} grasps)", cost)
        return self._take_top_off(f, action, index, "put_back_unstack", "the stack put back on the table; ", cost)

    def _take_top_off(self, f: SkillFailure, action: Action, index: int, remedy: str, prefix: str,
                      cost: float, alike: tuple[str, ...] = ()) -> list[Action]:
        """Take the top rider of the stack ``action`` names off the one below it (put back where it
        stood), forbid that edge (and the edges to ``alike``, objects shaped like the top), deliver the
        rest as it is and regroup the others."""
        objects = action.objects
        top, below = objects[-1], objects[-2]
        cost += self._remedy("unstack", (top,), below, lambda: self.ex.unstack(top, below))
        self.forbidden.update((below, o) for o in (top, *alike))
        also = f" (and {below} > {', '.join(alike)}: the same shape)" if alike else ""
        return self._regroup_after(f, action, index, tuple(objects[:-1]), remedy,
                                   f"{prefix}{top} taken off {below} and put back; {below} > {top} forbidden{also}", cost)

    def _answer_stack(self, f: SkillFailure, action: Action, queue: list[Action], index: int) -> list[Action]:
        oid, below = action.objects[0], action.target
        group = self._group_of(action, queue)
        cost = 0.0
        if f.holding:
            cost = self._remedy("put_back", (oid,), "table", lambda: self.ex.put_back(oid))
        partial = group[: group.index(below) + 1]
        if self.ex.can_pick(oid):
            self.forbidden.add((below, oid))
            remedy, detail = "forbid_edge", f"{below} > {oid} forbidden"
        else:
            remedy, detail = self._give_up_or_defer(oid, f, index, "stack")
        return self._regroup_after(f, action, index, partial, remedy, detail, cost)

    def _recover_stack(self, action: Action, failure: Failure, queue: list[Action], index: int) -> list[Action]:
        """A ``stack`` whose rest check failed (the object slid or toppled after release): the object
        is left where it fell when it stands upright on the table, else taken off its support and put
        back where it stood (given up if even that has no command); the edge is forbidden and what is
        left is regrouped, as for a skill failure."""
        from tamp.execution.checks import rest_record

        oid, below = action.objects[0], action.target
        group = self._group_of(action, queue)
        partial = group[: group.index(below) + 1]
        why = Infeasible("place", f"{oid} did not come to rest on {below}: {failure.reason}", (oid,))
        cost = 0.0
        if rest_record(self.world, oid, "table").ok:
            remedy, detail = "forbid_edge", f"{oid} stands on the table where it fell; {below} > {oid} forbidden"
        else:
            try:
                cost = self._remedy("unstack", (oid,), below, lambda: self.ex.unstack(oid, below))
                remedy, detail = "unstack", f"{oid} taken off {below} and put back; {below} > {oid} forbidden"
            except SkillFailure as f:
                self._give_up(oid, f"it did not come to rest on {below} and cannot be picked again: "
                                   f"{f.infeasible.message()}", index, "stack")
                remedy, detail = "give_up", f"{oid} given up (toppled)"
        self.forbidden.add((below, oid))
        return self._regroup_after(SkillFailure("stack", why), action, index, partial, remedy, detail, cost)

    def _give_up_or_defer(self, oid: str, f: SkillFailure, index: int, kind: str) -> tuple[str, str]:
        """An object no skill could pick: given up if it was already retried, else deferred behind the others."""
        if oid in self.retried:
            knock = f" (it was {self.knocked[oid]})" if oid in self.knocked else ""
            self._give_up(oid, f"no base pose and grasp can pick it: {f.infeasible.message()}{knock}", index, kind)
            return "give_up", f"{oid} given up"
        self.deferred.add(oid)
        return "defer", f"{oid} deferred (the others first)"

    def _regroup_after(self, f, action, index, partial, remedy, detail, cost) -> list[Action]:
        """Deliver the stack already built (``partial``, when two or more high), regroup the rest."""
        finishing: list[Action] = []
        exclude: list[str] = []
        if len(partial) >= 2:
            finishing = finishing_actions(self.scene, partial, self._poses(partial), action.group)
            exclude = list(partial)
        left = self._left(exclude)
        new = self._replan(left, action.group + (1 if finishing else 0))
        if finishing and (new or self.deferred):
            finishing.append(Action("return", action.group, (), "table", self._return_s()))
        stacks = sum(a.kind == "grasp_stack" for a in new)
        detail += f"; {len(left)} object(s) regrouped by {self.method} into {stacks} stack(s)"
        if finishing:
            detail += f"; the built stack {list(partial)} delivered as it is"
        self._note(index, f.kind, f.infeasible.objects, f.infeasible.message(), remedy, detail, cost)
        return finishing + new

    def _return_s(self) -> float:
        p = self.scene.params
        return p.L1 / p.v2

    def _answer_grasp_stack(self, f: SkillFailure, action: Action, queue: list[Action], index: int) -> list[Action]:
        bottom, riders = action.objects[0], list(action.objects[1:])
        if riders:
            # the stack stands where its bottom stood: any object shaped like the top (its category)
            # would block the bottom's grasps in the same way, so none goes there again
            top = riders[-1]
            alike = tuple(o for o in self.scene.ids if o != top and self.world.category(o) == self.world.category(top))
            return self._take_top_off(f, action, index, "unstack", "", 0.0, alike)
        if self.ex.can_pick(bottom):
            self._give_up(bottom, f"it can be picked but no free cabinet slot can take it: {f.infeasible.message()}",
                          index, "grasp_stack")
            remedy, detail = "give_up", f"{bottom} given up (no slot)"
        else:
            remedy, detail = self._give_up_or_defer(bottom, f, index, "grasp_stack")
        return self._regroup_after(f, action, index, (bottom,), remedy, detail, 0.0)
