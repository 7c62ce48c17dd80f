"""``tamp export``: an exported run, re-timed at scaled limits, written as CSV, JSON or a ROS 2 bag.

The input run is checked as one program first (:mod:`tamp.motion.run_check`); every motion is
re-timed on its planned path (:mod:`tamp.motion.retime`) unless both scales are 1; the result is
written as an export folder (:mod:`tamp.motion.export`, the one format) and checked again as one
program; a bag is written from the same checked events. Output appears only when complete: it is
built in a hidden folder next to ``out`` and renamed into place.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robots.config import load_robot_config
from tamp.errors import TampInputError
from tamp.motion.export import Event, MotionSegment, export_motion
from tamp.motion.manifest import GripperEntry, MotionEntry, read_manifest
from tamp.motion.program_clock import ProgramClock
from tamp.motion.retime import as_timed, retime, timed_within
from tamp.motion.run_check import check_manifest, check_run
from tamp.motion.trajectory_file import read_trajectory_file

EXPORT_FORMATS = ("csv", "json", "ros2-bag")
ALIKE = 0.01  # two concurrent motions stretched within 1 % of each other keep their overlap when re-timed


@dataclass(frozen=True)
class HandoffResult:
    """What ``tamp export`` wrote: where, how much motion time before and after, and fallbacks."""

    out: Path
    format: str
    speed_scale: float
    accel_scale: float
    motions: int
    seconds_before: float
    seconds_after: float
    stop_fallbacks: int
    bag: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        out = {"out": str(self.out), "format": self.format, "speed_scale": self.speed_scale,
               "accel_scale": self.accel_scale, "motions": self.motions,
               "motion_s_before": round(self.seconds_before, 6), "motion_s_after": round(self.seconds_after, 6),
               "blends_re_timed_with_stops": self.stop_fallbacks}
        if self.bag is not None:
            out["bag"] = self.bag
        return out


def check_scales(speed_scale: float, accel_scale: float | None) -> float:
    """The acceleration scale to use (S^2 by default); both must be in (0, 1]."""
    for name, v in (("--speed-scale", speed_scale), ("--accel-scale", accel_scale)):
        if v is not None and not 0.0 < v <= 1.0:  # NaN fails this too
            raise TampInputError(f"{name} {v}: must be in (0, 1] (a fraction of the robot's limits)")
    return speed_scale**2 if accel_scale is None else float(accel_scale)


def load_events(run_dir: str | Path, speed_scale: float = 1.0, accel_scale: float | None = None,
                ) -> tuple[list[Event], dict[str, Any], float]:
    """The run's events with every motion re-timed at the scaled limits; plus metadata and seconds before."""
    manifest = read_manifest(run_dir)
    summary = check_manifest(manifest)
    if summary.problem is not None:
        raise TampInputError(f"{summary.line()} (the run to export must pass `tamp check-trajectory --run`)")
    accel = check_scales(speed_scale, accel_scale)
    cfg = load_robot_config()
    robot = {"arm": cfg.arm, "base": cfg.base}
    scaled = speed_scale != 1.0 or accel != 1.0
    events: list[Event] = []
    stretch: dict[int, float] = {}  # event index -> re-timed / recorded duration
    program = ProgramClock()  # the re-timed program's
    for e in manifest.events:
        if isinstance(e, GripperEntry):
            events.append(e.event)
            continue
        assert isinstance(e, MotionEntry)
        path = e.json if e.json is not None else e.csv
        if scaled and e.json is None:
            raise TampInputError(f"{e.csv}: re-timing needs the motion's JSON file (its header has the waypoints)")
        traj = read_trajectory_file(path)
        if scaled:
            timed, lim = retime(traj, e.timing, robot[e.group], speed_scale, accel_scale)
        else:
            timed, lim = as_timed(traj, e.timing), timed_within(traj, robot[e.group])
        stretch[e.index] = timed.duration / traj.duration if traj.duration > 0 else 1.0
        partner, offset, start = e.concurrent_with, 0.0, program.start()
        if partner is not None:
            # the same share of the partner's re-timed span, only where both stretched alike and the
            # group is free then: that is the alignment whose joint sweep was checked; else one after the other
            aligned = program.start(partner, round(e.offset_s * stretch[partner] / timed.dt) * timed.dt)
            if (abs(stretch[e.index] - stretch[partner]) <= ALIKE * stretch[partner]
                    and aligned >= program.free_at[e.group] - timed.dt / 2):
                start, offset = aligned, aligned - program.start_at[partner]
            else:
                partner = None
        program.run(e.index, e.group, start, timed.duration)
        # the scale against the robot's limits: an export of an export compounds (0.5 of 0.5 is 0.25)
        events.append(MotionSegment(e.kind, timed, lim, e.speed_scale * speed_scale, e.label,
                                    accel if scaled else None, partner, offset))
    meta = dict(manifest.metadata)
    meta["exported_from"] = str(manifest.run_dir)
    before = meta.get("speed_scale", 1.0)
    meta.update(speed_scale=(before if isinstance(before, (int, float)) else 1.0) * speed_scale, accel_scale=accel)
    return events, meta, summary.motion_seconds


def check_output_path(out: str | Path) -> Path:
    """``out`` must not exist and must be creatable (tamp.checks), checked before any work."""
    from tamp.checks import check_output_path as writable

    target = writable(out, folder=True, what="-o")
    if os.path.lexists(target):
        raise TampInputError(f"-o {out}: already exists; remove it or choose another -o")
    return target


def export_run(run_dir: str | Path, out: str | Path, fmt: str = "csv", speed_scale: float = 1.0,
               accel_scale: float | None = None, bag_storage: str = "sqlite3") -> HandoffResult:
    """Re-time ``run_dir`` and write it to ``out`` as ``fmt``; the output passes the run checker."""
    if fmt not in EXPORT_FORMATS:
        raise TampInputError(f"--format {fmt}: use one of {', '.join(EXPORT_FORMATS)}")
    if fmt == "ros2-bag" and importlib.util.find_spec("rosbags") is None:
        raise TampInputError("--format ros2-bag needs the rosbags package: pip install 'tamp[export]'")
    target = check_output_path(out)
    events, meta, before = load_events(run_dir, speed_scale, accel_scale)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent if str(target.parent) else "."))
    try:
        folder = tmp / "export"
        formats = ("csv", "json") if fmt == "ros2-bag" else (fmt,)
        export_motion(events, folder, meta, formats=formats)
        summary = check_run(folder)
        if summary.problem is not None:
            raise TampInputError(f"the re-timed run fails the run check: {summary.problem.message}")
        bag = None
        if fmt == "ros2-bag":
            from tamp.motion.rosbag_export import write_bag

            bag = write_bag(events, tmp / "bag", load_robot_config().gripper.max_width, bag_storage, meta)
            os.replace(tmp / "bag", target)
            bag["bag"] = str(target)
        else:
            os.replace(folder, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    fallbacks = sum(1 for ev in events if isinstance(ev, MotionSegment) and "re-timed with stops" in ev.trajectory.note)
    return HandoffResult(target, fmt, speed_scale, check_scales(speed_scale, accel_scale),
                         sum(isinstance(ev, MotionSegment) for ev in events), before,
                         summary.motion_seconds, fallbacks, bag)

