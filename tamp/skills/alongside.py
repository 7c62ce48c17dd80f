"""Arm motions during a drive: the arm sets off for its next pose while the base is still driving.

A skill plans its motions one after another (a tuck, the drive, the transit or transfer that
follows it); :func:`run_alongside` then overlaps them where the whole-body sweep is free: the tuck
starts with the drive, and the motion after the drive starts so that it ends with it (or, where
that sweep collides, half of it overlapping). Each overlap is checked on the base and arm together
(``world_checker(group="body")``) over the whole arm motion at its place on the drive (the base
standing at its goal once the drive is over); before and after it each motion keeps
the check it was planned with (the drive with the arm where it stands, the arm motion at the
drive's goal). Only kinematic motions (nothing friction-held on board) are overlapped.
"""

from __future__ import annotations

import numpy as np

from tamp.motion.timing import first_invalid_sample
from tamp.motion.trajectory import DT
from tamp.skills.command import KINEMATIC, Motion, Step, Together

OVERLAPS = (1.0, 0.5)  # fractions of the motion after a drive run during it, tried in order
RESOLUTION = 0.02  # largest step (rad, m, combined L2) between two checked whole-body samples


def sweep(drive_q: np.ndarray, arm_q: np.ndarray, offset: int) -> np.ndarray:
    """The whole-body samples (base x, y, yaw, 7 arm joints) of arm motion ``arm_q`` started at
    sample ``offset`` of drive ``drive_q`` (the base stands at its goal once the drive is over)."""
    k = offset + np.arange(len(arm_q))
    return np.hstack([drive_q[np.minimum(k, len(drive_q) - 1)], arm_q])


def _arm(step: Step | None) -> Motion | None:
    """``step`` if it is a kinematic arm motion that moves (a 1-sample hold is not played)."""
    ok = (isinstance(step, Motion) and step.group == "arm" and step.mode == KINEMATIC
          and step.motion.trajectory.samples >= 2)
    return step if ok else None


def _samples(m: Motion) -> int:
    return m.motion.trajectory.samples - 1


def together(drive: Motion, before: Motion | None, after: Motion | None, is_valid) -> Together | None:
    """``before`` (an arm motion that ends in the arm pose the drive was planned with) run from the
    drive's start and ``after`` (from the arm pose the drive leaves) run to end with the drive,
    each where ``is_valid`` (base + arm) holds on its whole-body sweep; None when neither fits."""
    arm, offsets = [], []
    busy = lead = 0  # samples of the drive during which the arm is already moving; arm motions before it
    q = drive.motion.trajectory.q
    if before is not None and first_invalid_sample(sweep(q, before.motion.trajectory.q, 0), is_valid,
                                                   RESOLUTION) is None:
        arm.append(before)
        offsets.append(0.0)
        busy, lead = _samples(before), 1
    if after is not None:
        n, tried = _samples(after), set()
        for frac in OVERLAPS:
            start = max(busy, _samples(drive) - int(round(frac * n)))
            if start >= _samples(drive):
                break
            if start in tried:  # (both fractions clamped to where the arm is free: the same sweep)
                continue
            tried.add(start)
            if first_invalid_sample(sweep(q, after.motion.trajectory.q, start), is_valid, RESOLUTION) is None:
                arm.append(after)
                offsets.append(start * DT)
                break
    if not arm:
        return None
    return Together(drive, tuple(arm), tuple(offsets), drive.phase, lead)


def run_alongside(world, steps: list[Step], held_clearance: float = 0.0) -> list[Step]:
    """``steps`` with each kinematic drive merged with the arm motions right before and after it
    (:func:`together`) where their sweeps are free. Call it right after planning the motion that
    follows the drive, before anything is grasped or released (the check is made for what the
    robot holds now); ``held_clearance``: the gap held objects keep, as on the drive. The robot is
    left where it was."""
    from tamp.motion.world_adapter import world_checker

    drives = [i for i, s in enumerate(steps) if isinstance(s, Motion) and s.group == "base" and s.mode == KINEMATIC]
    if not drives:
        return steps
    base, arm = world.robot.base_pose(), world.robot.arm_q()
    try:  # pairs near one at the end stay allowed as close as they are there (world_checker's gap_start)
        is_valid = world_checker(world, "body", held_clearance=held_clearance)
        out: list[Step] = []
        i = 0
        while i < len(steps):
            s = steps[i]
            if i not in drives:
                out.append(s)
                i += 1
                continue
            before = _arm(out[-1]) if out else None
            after = _arm(steps[i + 1]) if i + 1 < len(steps) else None
            merged = together(s, before, after, is_valid)
            if merged is None:
                out.append(s)
                i += 1
                continue
            if merged.lead:
                out.pop()
            out.append(merged)
            i += 2 if after is not None and merged.arm[-1] is after else 1
        return out
    finally:
        world.set_robot(base=base, arm=arm)
