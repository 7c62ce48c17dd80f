"""Executing a skill's :class:`tamp.skills.command.Command` on a World, step by step, with records.

Motions are already planned and timed (tamp.skills); here they are replayed: free-space motions
kinematically (the robot is set sample by sample only where a GIF frame is due, then at the goal),
motions carrying friction-held riders in physics at the world's 500 Hz step, tracking every
second 1 ms sample (scenes.world_physics.follow; a drive's constant-velocity stretch glides where
the stack rests on the hand), so their executed time is the trajectory's duration; a drive with arm
motions during it (:class:`tamp.skills.command.Together`) kinematically, recorded and exported
in planned order (a tuck, the drive alongside it from its start, the motion after the drive
alongside the drive from its offset). Closing the fingers,
the release, the retreat after it and settling always run in physics. Every step is recorded
(:class:`tamp.execution.report.StepRecord`) and every motion kept for export
(:mod:`tamp.motion.export` events).
"""

from __future__ import annotations

import numpy as np

from robots.kinematics import wrap_angle
from tamp.execution.gif import GifRecorder
from tamp.execution.report import StepRecord
from tamp.motion.trajectory import TimedTrajectory
from tamp.skills.command import (
    PHYSICS,
    Attach,
    Close,
    Command,
    Detach,
    Motion,
    Open,
    Settle,
    Together,
)

EXPORT_KIND = {"transit": "transit", "transfer": "transfer", "approach": "approach", "place": "approach",
               "retreat": "retreat", "lift": "retreat", "base": "base"}
BASE_TOL, BASE_YAW_TOL = 0.005, 0.01  # m, rad: how close a replayed base motion must end to its goal


class ExecutionError(RuntimeError):
    """A step could not be done: ``stage`` (what was being done), ``object_id``, ``reason``."""

    def __init__(self, stage: str, object_id: str, reason: str):
        super().__init__(f"{stage} ({object_id or '-'}): {reason}")
        self.stage, self.object_id, self.reason = stage, object_id, reason


class StepRunner:
    """Executes commands on ``world``; keeps the executed clock, the step records and the exports."""

    def __init__(self, world, *, gif: GifRecorder | None = None):
        self.world, self.gif = world, gif
        self.limits, self.base_limits = world.config.arm, world.config.base  # the world's robot config
        self.clock = 0.0
        self.steps: list[StepRecord] = []
        self.exports: list = []  # MotionSegment / GripperEvent, in execution order
        self.released: dict[str, np.ndarray] = {}  # poses of what the last Detach let go, at release
        if gif is not None:
            gif.capture(world, 0.0)

    def take_steps(self) -> list[StepRecord]:
        """The steps recorded since the last call (one action's worth)."""
        out, self.steps = self.steps, []
        return out

    def execute(self, command: Command, phase: str | tuple[str, ...] | None = None) -> None:
        """Run ``command``'s steps (only those of ``phase``, one or several, when given) in order."""
        phases = (phase,) if isinstance(phase, str) else phase
        for step in command.steps:
            if phases is not None and step.phase not in phases:
                continue
            if isinstance(step, Motion):
                self.play(step)
            elif isinstance(step, Together):
                self.play_together(step)
            elif isinstance(step, Open):
                self.open_to(step.width, step.label)
            elif isinstance(step, Close):
                self.close_on(step.object_id, step.label)
            elif isinstance(step, Attach):
                self.world.attach(step.object_id, riders=list(step.riders))
            elif isinstance(step, Detach):
                self.released = {o: self.world.object_pose(o) for o in self.world.grasp.held}
                self.world.detach()
            elif isinstance(step, Settle):
                self.settle(step.seconds, step.label)

    # --- recording --------------------------------------------------------------------------
    def _record(self, step: Motion, alongside: tuple[int, float] | None = None) -> None:
        """Record and keep for export; ``alongside``: (export index, offset s) of the motion of the
        other group this one runs alongside, starting that long after it started."""
        from tamp.motion.export import MotionSegment

        tr = step.motion.trajectory
        robot = self.base_limits if step.group == "base" else self.limits
        lim = step.motion.limits or robot  # a slowed motion records the limits it was timed within
        partner, offset = alongside if alongside is not None else (None, 0.0)
        self.exports.append(MotionSegment(EXPORT_KIND[step.kind], tr, lim, label=step.label,
                                          concurrent_with=partner, offset_s=offset))
        self.steps.append(StepRecord(step.kind, step.label, tr.duration, tr.timing, tr.requested, tr.note, step.mode,
                                     len(self.exports) - 1, None if alongside is None else offset))

    def _gripper_event(self, action: str, width: float, label: str, force: float | None = None) -> None:
        from tamp.motion.export import GripperEvent

        speed = self.world.config.gripper.max_speed
        self.exports.append(GripperEvent(action, float(width), speed, force=force, label=label))

    # --- replay -----------------------------------------------------------------------------
    def play(self, step: Motion) -> None:
        """Replay a planned motion (kinematic or physics) and record it."""
        tr = step.motion.trajectory
        if tr.samples < 2:  # already there: a hold, nothing to execute or export
            return
        self._replay(tr, step.group, step.mode)
        self._record(step)
        if step.group == "base":
            err = self.world.robot.base_pose() - tr.q[-1]
            err[2] = wrap_angle(err[2])
            if np.abs(err[:2]).max() > BASE_TOL or abs(err[2]) > BASE_YAW_TOL:
                raise ExecutionError(f"base motion ({step.label})", "", f"the base ended {np.round(err, 4).tolist()} "
                                     "(x, y, yaw) from its goal")

    def play_together(self, step: Together) -> None:
        """Replay a drive and the arm motions during it (kinematically) and record each motion."""
        if any(m.mode == PHYSICS for m in step.motions):
            raise ValueError("a drive with arm motions during it is replayed kinematically only")
        w, drive = self.world, step.drive.motion.trajectory
        dt = drive.dt
        starts = [int(round(off / dt)) for off in step.offsets]
        arms = [m.motion.trajectory for m in step.arm]
        n = int(round(step.duration_s / dt))
        if self.gif is not None:
            for k in range(1, n + 1):
                if not self.gif.due(self.clock + k * dt):
                    continue
                j = max([i for i, s0 in enumerate(starts) if s0 <= k], default=None)
                arm = arms[0].q[0] if j is None else arms[j].q[min(k - starts[j], arms[j].samples - 1)]
                w.set_robot(base=drive.q[min(k, drive.samples - 1)], arm=arm)
                self.gif.capture(w, self.clock + k * dt)
        w.set_robot(base=drive.q[-1], arm=arms[-1].q[-1])
        w.command(base=drive.q[-1], arm=arms[-1].q[-1])
        # recorded and exported in planned order (a tuck, the drive, the arm motion after it), so
        # running the exported events one after another is the plan as it was checked motion by
        # motion; the drive runs alongside a tuck from its start, the motion after it from its offset
        if step.lead:
            self._record(step.arm[0])  # the tuck: the drive starts with it
        self._record(step.drive, (len(self.exports) - 1, 0.0) if step.lead else None)
        drive_index = len(self.exports) - 1
        for m, off in zip(step.arm[step.lead:], step.offsets[step.lead:], strict=True):
            self._record(m, (drive_index, off))
        self.clock += n * dt

    def _replay(self, tr: TimedTrajectory, group: str, mode: str) -> None:
        w = self.world
        if mode == PHYSICS:
            from scenes.world_physics import follow

            def frame(k: int) -> None:
                if self.gif is not None and self.gif.due(self.clock + k * tr.dt):
                    self.gif.capture(w, self.clock + k * tr.dt)

            follow(w, tr.q, tr.dq, tr.dt, group, hold_arm=w.robot.arm_q() if group == "base" else None,
                   each=frame if self.gif is not None else None, cruise=group == "base")
            w.command(**{group: tr.q[-1]})
        else:
            if self.gif is not None:
                for k in range(1, tr.samples):
                    if self.gif.due(self.clock + k * tr.dt):
                        w.set_robot(**{group: tr.q[k]})
                        self.gif.capture(w, self.clock + k * tr.dt)
            w.set_robot(**{group: tr.q[-1]})
            w.command(**{group: tr.q[-1]})
        self.clock += tr.duration

    def _advance(self, seconds: float) -> None:
        """Physics for ``seconds`` (robot holding its targets), frames included."""
        steps = int(round(seconds / self.world.time_step))
        for k in range(steps):
            self.world.step(1)
            t = self.clock + (k + 1) * self.world.time_step
            if self.gif is not None and self.gif.due(t):
                self.gif.capture(self.world, t)
        self.clock += steps * self.world.time_step

    # --- gripper and settling (physics) -----------------------------------------------------
    def close_on(self, object_id: str, label: str, max_seconds: float = 1.5) -> float:
        """Close the fingers in physics until both touch ``object_id``; returns the contact width."""
        from scenes.world_physics import close_gripper

        w = self.world
        t0 = w.time
        try:
            width = close_gripper(w, object_id, max_seconds)
        except RuntimeError as exc:
            raise ExecutionError("grasp", object_id, str(exc)) from None
        took = w.time - t0
        self.clock += took
        if self.gif is not None:
            self.gif.maybe(w, self.clock)
        self._gripper_event("grasp", width, label, force=w.config.gripper.grasp_force)
        self.steps.append(StepRecord("gripper", label, took, mode=PHYSICS, export_index=len(self.exports) - 1))
        return width

    def open_to(self, width: float, label: str) -> None:
        """Open the fingers to ``width`` in physics, for the time the Franka Hand needs at its speed."""
        w = self.world
        seconds = abs(width - w.robot.gripper_width()) / w.config.gripper.max_speed + 0.05
        w.command(gripper=width)
        self._advance(seconds)
        self._gripper_event("move", width, label)
        self.steps.append(StepRecord("gripper", label, float(round(seconds / w.time_step) * w.time_step), mode=PHYSICS,
                                     export_index=len(self.exports) - 1))

    def settle(self, seconds: float, label: str) -> None:
        self._advance(seconds)
        self.steps.append(StepRecord("settle", label, float(round(seconds / self.world.time_step) * self.world.time_step),
                                     mode=PHYSICS))
