"""What a skill returns: a complete, timed :class:`Command` (steps to execute) or :class:`Infeasible`.

A command is found *before* anything moves (tamp.skills.pick / place / drive plan it inside
``World.saved()``), so executing it only replays timed, collision-checked trajectories and runs
the contact events in physics. Steps:

- :class:`Motion`: a timed arm or base trajectory (``group`` arm / base) with its kind (transit,
  transfer, approach, place, retreat, base), a label, and the replay mode (kinematic, or physics
  when friction-held riders are on board);
- :class:`Open`: move the fingers to a width, timed in physics (before a grasp, and at a release);
- :class:`Close`: close the fingers on an object in physics until both touch it;
- :class:`Attach` / :class:`Detach`: the fixed grasp constraint (riders stay friction-held);
- :class:`Settle`: physics with the robot holding still;
- :class:`Together`: a base drive with arm motions during it (kinematic, nothing friction-held on
  board): each arm motion starts a given time after the drive starts, and its sweep with the
  moving base was collision-checked as a whole (tamp.skills.alongside).

Each step has a ``phase``: the executor runs a place command's ``"carry"`` steps (the drive to
where it places) as the task plan's transport action and the rest as its place action, and may run
a pick command's ``"reach"`` steps (open, drive, transit to the pre-grasp) as the drive back to the
table before it, the rest as the pick's own action.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tamp.motion.pipeline import TimedMotion

KINEMATIC, PHYSICS = "kinematic", "physics"


@dataclass(frozen=True, eq=False)
class Motion:
    """A planned and timed motion of the arm or the base, replayed as recorded."""

    group: str  # "arm" or "base"
    kind: str  # transit / transfer / approach / place / retreat / base
    motion: TimedMotion
    label: str
    mode: str = KINEMATIC
    phase: str = "main"


@dataclass(frozen=True)
class Open:
    """Move the fingers to ``width`` (m) in physics at the hand's speed (before a grasp, at a release)."""

    width: float
    label: str
    phase: str = "main"


@dataclass(frozen=True)
class Close:
    """Close the fingers on ``object_id`` in physics until both touch it."""

    object_id: str
    label: str
    phase: str = "main"


@dataclass(frozen=True)
class Attach:
    """Hold ``object_id`` with the fixed constraint; ``riders`` ride on it held by friction."""

    object_id: str
    riders: tuple[str, ...] = ()
    phase: str = "main"


@dataclass(frozen=True)
class Detach:
    object_id: str
    phase: str = "main"


@dataclass(frozen=True)
class Settle:
    seconds: float
    label: str
    phase: str = "main"


@dataclass(frozen=True, eq=False)
class Together:
    """A drive with arm motions during it: ``arm[k]`` starts ``offsets[k]`` s after ``drive`` starts.

    The arm motions follow each other (each starts after the one before has ended); the last may
    end after the drive. Replayed kinematically; exported in planned order: a tuck (``lead``), the
    drive ``concurrent_with`` it at offset 0, then the arm motion after the drive ``concurrent_with``
    the drive at its offset (tamp.motion.export). It takes the drive's phase, so a carry's transfer
    run during the carry belongs to the transport action.
    """

    drive: Motion
    arm: tuple[Motion, ...]
    offsets: tuple[float, ...]
    phase: str = "main"
    lead: int = 0  # how many of ``arm`` were planned before the drive (a tuck), the rest after it

    def in_sequence(self) -> tuple[Motion, ...]:
        """The motions one after another, as planned: also a valid (slower) way to run them."""
        return (*self.arm[:self.lead], self.drive, *self.arm[self.lead:])

    def __post_init__(self) -> None:
        if self.drive.group != "base" or any(m.group != "arm" for m in self.arm):
            raise ValueError("Together: one base drive and arm motions")
        if len(self.arm) != len(self.offsets) or not self.arm:
            raise ValueError("Together: one offset per arm motion, at least one arm motion")
        if self.lead not in (0, 1) or (self.lead and self.offsets[0] != 0.0):
            raise ValueError("Together: at most one arm motion before the drive (a tuck), starting with it")
        end = 0.0
        for m, off in zip(self.arm, self.offsets, strict=True):
            if off < end - 1e-9:
                raise ValueError(f"Together: arm motion {m.label!r} starts at {off:.3f} s, before the one "
                                 f"before it ends ({end:.3f} s)")
            end = off + m.motion.trajectory.duration

    @property
    def duration_s(self) -> float:
        """From the drive's start to the end of whichever ends last."""
        arm_end = self.offsets[-1] + self.arm[-1].motion.trajectory.duration
        return max(self.drive.motion.trajectory.duration, arm_end)

    @property
    def motions(self) -> tuple[Motion, ...]:
        return (self.drive, *self.arm)


Step = Motion | Open | Close | Attach | Detach | Settle | Together


@dataclass(frozen=True, eq=False)
class Command:
    """A feasible skill instance: its steps and what it chose (base pose, grasp, place pose)."""

    skill: str  # pick / place / drive
    objects: tuple[str, ...]
    steps: tuple[Step, ...]
    base: np.ndarray | None = None
    grasp: object | None = None  # tamp.grasps.Grasp for picks
    place_pose: np.ndarray | None = None  # where the held object is released (places)
    support: str = ""
    expected_xy: tuple[float, float] | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def duration_s(self) -> float:
        """The planned duration of the timed motions (contact events excluded; motions during a
        drive count once, in the drive's span)."""
        return float(sum(s.motion.trajectory.duration if isinstance(s, Motion) else s.duration_s
                         for s in self.steps if isinstance(s, Motion | Together)))

    def motions(self) -> tuple[Motion, ...]:
        """Every timed motion, those of a :class:`Together` included, in the order they were planned."""
        out: list[Motion] = []
        for s in self.steps:
            out += [s] if isinstance(s, Motion) else list(s.in_sequence()) if isinstance(s, Together) else []
        return tuple(out)

    def phase(self, name: str) -> tuple[Step, ...]:
        return tuple(s for s in self.steps if s.phase == name)


@dataclass(frozen=True)
class Infeasible:
    """No command was found: why (one line), the objects involved, and the rejected candidates.

    ``stage``: pick / place / drive; ``counts``: reason -> how many candidates it rejected.
    """

    stage: str
    reason: str
    objects: tuple[str, ...]
    counts: tuple[tuple[str, int], ...] = ()

    def __bool__(self) -> bool:  # an Infeasible is falsy, a Command truthy
        return False

    def message(self) -> str:
        detail = ", ".join(f"{k}: {v}" for k, v in self.counts)
        return f"{self.reason}" + (f" (candidates rejected: {detail})" if detail else "")
