"""Check an exported run (``manifest.json`` + files) as one continuous program for a real robot.

What "continuous program" means here, checked in event order and stopping at the first problem:

- events are listed in run order (``index`` 0, 1, 2, ...; a file named ``NNN_...`` belongs to event NNN);
- every motion file passes the per-file check (:mod:`tamp.motion.limit_check`) against the robot's
  limits (robots/panda_mobile_limits.json), so each motion starts and ends at rest; its CSV and
  JSON hold the same samples, and the manifest's ``samples`` / ``duration`` match them;
- an arm file moves the 7 arm joints and a base file the base's (x, y, yaw);
- each motion starts where the previous motion of the same group ended, within
  :data:`JOIN_TOLERANCE` (rad for joints and yaw, m for x/y; the simulator's settle offset after
  a physics-replayed motion measured up to 1.1e-5), so nothing moves between two motions of a group;
- motions run one at a time: the base and the arm never move together, unless a motion says
  ``"concurrent_with": j`` (the last motion of the other group before it, with no gripper event
  between): it then starts ``"offset_s"`` (default 0) after event j starts, and not before the
  previous motion of its own group has ended; every other event starts when all before it ended;
- gripper events sit between motions, within the Franka Hand's width and speed; a grasp closes
  from an opening at least as wide as its width, within :data:`WIDTH_TOLERANCE` (the program starts with the hand open, as the
  simulated robot does; every move sets the opening, so a grasp after a narrow release needs a
  move that opens the hand first); the gripper
  holds an object from a grasp to the next release; a transfer moves only while holding, a
  transit only while not, and a retreat right after an approach needs a gripper event between
  them (a missing grasp or release).

There are no blended joins in the format (libfranka starts each motion at rest), so every join
is checked for rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robots.config import GripperLimits, load_robot_config
from robots.kinematics import wrap_angle
from robots.limits import JointLimits
from tamp.errors import TampInputError
from tamp.motion.manifest import GripperEntry, MotionEntry, RunManifest, read_manifest
from tamp.motion.program_clock import ProgramClock
from tamp.motion.trajectory import DT
from tamp.motion.trajectory_file import LoadedTrajectory, check_trajectory_file

JOIN_TOLERANCE = 5e-5  # rad (or m): largest allowed jump from one motion's end to the next one's start
WIDTH_TOLERANCE = 1e-4  # m a grasp may be wider than the opening before it (the fingers close from there onto the object)


@dataclass(frozen=True)
class Problem:
    """The first thing that breaks the program, tied to an event where there is one."""

    event: int | None
    message: str


@dataclass(frozen=True)
class RunSummary:
    """What a run check saw: counts, motion time, and the first problem (None when it passes)."""

    run_dir: Path
    arm_motions: int
    base_motions: int
    gripper_events: int
    motion_seconds: float
    problem: Problem | None
    program_seconds: float = 0.0  # first motion's start to last motion's end (less than motion_seconds with overlaps)

    @property
    def ok(self) -> bool:
        return self.problem is None

    def line(self) -> str:
        """One line: ``DIR: ok, ...`` or the problem."""
        if self.problem is not None:
            return f"{self.run_dir / 'manifest.json'}: {self.problem.message}"
        return (
            f"{self.run_dir}: ok, {self.arm_motions} arm motions, {self.base_motions} base motions, "
            f"{self.gripper_events} gripper events, {self.motion_seconds:.3f} s of motion in a "
            f"{self.program_seconds:.3f} s program; one at a time or where marked concurrent, "
            f"joins within {JOIN_TOLERANCE:g} and at rest, every file within the robot's limits"
        )


def _describe(e: MotionEntry | GripperEntry) -> str:
    what = f"gripper {e.event.action}" if isinstance(e, GripperEntry) else e.kind
    return f"event {e.index} ({what} {e.label!r})" if e.label else f"event {e.index} ({what})"


def _stem_index(path: Path) -> int | None:
    head = path.name.split("_", 1)[0]
    return int(head) if head.isdigit() and len(head) == 3 else None


def _join_gap(prev: np.ndarray, start: np.ndarray, limits: JointLimits) -> np.ndarray:
    gap = start - prev
    wrap = np.array(limits.wrap, dtype=bool)
    gap[wrap] = wrap_angle(gap[wrap])
    return np.abs(gap)


def _load_motion(e: MotionEntry, limits: JointLimits) -> tuple[LoadedTrajectory | None, str]:
    """Read and limit-check the motion's files; (trajectory, '') or (None, what is wrong)."""
    loaded = []
    for path in (e.json, e.csv):
        if path is None:
            continue
        try:
            traj, violation = check_trajectory_file(path, limits)
        except TampInputError as exc:
            return None, f"{exc}"
        if violation is not None:
            return None, f"{path.name}: {violation.message(DT)}"
        if path.suffix == ".json" and traj.joint_names != limits.names:
            return None, f"{path.name}: joints {list(traj.joint_names)}, a {e.group} motion moves {list(limits.names)}"
        loaded.append(traj)
    first = loaded[0]
    for other in loaded[1:]:
        for name, a, b in (("positions", first.q, other.q), ("velocities", first.dq, other.dq),
                           ("accelerations", first.ddq, other.ddq)):
            if a.shape != b.shape:
                return None, f"{first.path.name} has {len(a)} samples, {other.path.name} {len(b)}"
            diff = np.flatnonzero(np.any(np.abs(a - b) > 1e-9 * np.maximum(1.0, np.abs(a)), axis=1))
            if diff.size:
                return None, f"{first.path.name} and {other.path.name} differ in {name} at sample {int(diff[0])}"
    if e.samples is not None and e.samples != len(first.t):
        return None, f"the manifest says {e.samples} samples, {first.path.name} has {len(first.t)}"
    if e.duration is not None and abs(e.duration - first.duration) > 1e-9:
        return None, f"the manifest says {e.duration:g} s, {first.path.name} lasts {first.duration:.3f} s"
    return first, ""


def _gripper_problem(e: GripperEntry, grip: GripperLimits) -> str:
    ev = e.event
    if not 0.0 <= ev.width <= grip.max_width + 1e-9:
        return f"width {ev.width:g} m is outside the Franka Hand's 0..{grip.max_width:g} m"
    if not 0.0 < ev.speed <= grip.max_speed + 1e-9:
        return f"speed {ev.speed:g} m/s is outside the Franka Hand's (0, {grip.max_speed:g}] m/s"
    if ev.action == "grasp" and not (ev.force or 0.0) > 0.0:
        return f"grasp force {ev.force!r} must be > 0 N"
    return ""


def check_manifest(manifest: RunManifest) -> RunSummary:
    """Check a read manifest as one program; the summary names the first problem."""
    cfg = load_robot_config()
    limits = {"arm": cfg.arm, "base": cfg.base}
    ends: dict[str, tuple[np.ndarray, MotionEntry]] = {}
    counts = {"arm": 0, "base": 0, "gripper": 0}
    seconds = 0.0
    holding: int | None = None  # event index of the grasp that holds an object
    opening, opened_at = cfg.gripper.max_width, None  # the hand's width and the event that set it
    open_approach: MotionEntry | None = None  # an approach with no gripper event after it yet
    last_gripper = -1
    last_motion: dict[str, MotionEntry] = {}
    program = ProgramClock()

    def result(problem: Problem | None) -> RunSummary:
        return RunSummary(manifest.run_dir, counts["arm"], counts["base"], counts["gripper"], seconds, problem,
                          float(program.now))

    if not manifest.events:
        return result(Problem(None, "the manifest lists no events: there is no program to run (export a run again)"))
    for pos, e in enumerate(manifest.events):
        if e.index != pos:
            return result(Problem(e.index, f"event at position {pos} has index {e.index}: events must be "
                                           "listed in run order, numbered 0, 1, 2, ... (reordered or missing?)"))
        if isinstance(e, GripperEntry):
            if why := _gripper_problem(e, cfg.gripper):
                return result(Problem(e.index, f"{_describe(e)}: {why}"))
            if e.event.action == "grasp":
                if holding is not None:
                    return result(Problem(e.index, f"{_describe(e)}: the gripper still holds the object grasped "
                                                   f"at event {holding}: a release is missing"))
                if e.event.width > opening + WIDTH_TOLERANCE:
                    since = "at the start" if opened_at is None else f"since event {opened_at}"
                    return result(Problem(e.index, f"{_describe(e)}: width {e.event.width:g} m, but the hand is "
                                                   f"open {opening:g} m {since}: a move that opens it is missing"))
                holding = e.index
            else:
                holding = None
            opening, opened_at = e.event.width, e.index
            open_approach, last_gripper = None, e.index
            counts["gripper"] += 1
            continue
        for path in (e.json, e.csv):
            if path is not None and (k := _stem_index(path)) is not None and k != e.index:
                return result(Problem(e.index, f"{_describe(e)}: its file {path.name} belongs to event {k} "
                                               "(reordered motion?)"))
        lim = limits[e.group]
        traj, why = _load_motion(e, lim)
        if traj is None:
            return result(Problem(e.index, f"{_describe(e)}: {why}"))
        if e.concurrent_with is not None:
            other = "base" if e.group == "arm" else "arm"
            partner = last_motion.get(other)
            if partner is None or partner.index != e.concurrent_with or last_gripper > partner.index:
                return result(Problem(e.index, f"{_describe(e)}: concurrent_with {e.concurrent_with} must name "
                                               f"the last {other} motion before it, with no gripper event between"))
            start = program.start(e.concurrent_with, e.offset_s)
            if start < program.free_at[e.group] - DT / 2:
                return result(Problem(e.index, f"{_describe(e)}: starts at {start:.3f} s (offset_s {e.offset_s:g} "
                                               f"after event {e.concurrent_with}), before the {e.group}'s motion "
                                               f"before it ends at {program.free_at[e.group]:.3f} s"))
        else:
            start = program.start()
        if e.group in ends:
            prev, prev_entry = ends[e.group]
            gap = _join_gap(prev, traj.q[0], lim)
            j = int(np.argmax(gap))
            if gap[j] > JOIN_TOLERANCE:
                return result(Problem(e.index, (
                    f"{_describe(e)} starts {gap[j]:.3g} from where event {prev_entry.index} ended "
                    f"({lim.names[j]}: {prev[j]:.6g} -> {traj.q[0, j]:.6g}); joins must be within "
                    f"{JOIN_TOLERANCE:g} (a gap or a reordered motion)")))
        if e.kind == "transfer" and holding is None:
            return result(Problem(e.index, f"{_describe(e)}: a transfer with nothing grasped: a grasp event is "
                                           "missing before it"))
        if e.kind == "transit" and holding is not None:
            return result(Problem(e.index, f"{_describe(e)}: a transit while holding the object grasped at event "
                                           f"{holding}: a release event is missing before it"))
        if e.kind == "retreat" and open_approach is not None:
            return result(Problem(e.index, f"{_describe(e)}: a retreat right after the approach at event "
                                           f"{open_approach.index} with no gripper event between: a grasp or "
                                           "release is missing"))
        if e.group == "arm":
            open_approach = e if e.kind == "approach" else None
        ends[e.group] = (traj.q[-1].copy(), e)
        last_motion[e.group] = e
        program.run(e.index, e.group, start, traj.duration)
        counts[e.group] += 1
        seconds += traj.duration
    return result(None)


def check_run(run_dir: str | Path) -> RunSummary:
    """Read ``run_dir/manifest.json`` and check it as one program (malformed input raises TampInputError)."""
    return check_manifest(read_manifest(run_dir))
