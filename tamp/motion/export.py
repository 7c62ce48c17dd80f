"""Real-robot export: per motion a JointTrajectory-shaped JSON and a 1 kHz CSV, plus an event list.

Layout of an export folder::

    manifest.json         format, dt, limits used, speed scale, the ordered events
    000_transit.json      {"header": {...}, "joint_names": [...], "points": [...]}
    000_transit.csv       t,q1,...,q7,dq1,...,dq7,ddq1,...,ddq7 (one row per ms, t from 0)
    001_... (gripper and base events are entries in manifest.json; base motions get files too)

JSON points follow ``trajectory_msgs/JointTrajectory`` (positions, velocities, accelerations,
``time_from_start`` as ``{"sec", "nanosec"}``), one point per 1 ms sample, so a validator can
difference them exactly like the CSV. Positions are written with 17 significant digits (exact
round trip: finite-difference jerk is sensitive to rounding), derivatives with 12. The JSON
header keeps the planned waypoints (``waypoints``), so ``tamp export`` can re-time the same path
at other limits without the simulator.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robots.limits import JointLimits
from tamp.atomic_write import write_json_atomic, write_text_atomic
from tamp.motion.trajectory import DT, TimedTrajectory

EXPORT_FORMAT = "tamp-motion-export/1"
TRAJECTORY_FORMAT = "tamp-joint-trajectory/1"
SEGMENT_KINDS = ("transit", "transfer", "approach", "retreat", "base")
GRIPPER_ACTIONS = ("move", "grasp", "release")
EXPORT_FILE_FORMATS = ("csv", "json")


@dataclass(frozen=True, eq=False)
class MotionSegment:
    """One timed motion to export: the arm (transit/transfer/approach/retreat) or the base."""

    kind: str
    trajectory: TimedTrajectory
    limits: JointLimits
    speed_scale: float = 1.0
    label: str = ""
    accel_scale: float | None = None  # None: the acceleration scale that goes with speed_scale (its square)
    concurrent_with: int | None = None  # index of a motion of the other group this one runs alongside
    offset_s: float = 0.0  # with concurrent_with: starts this long after that motion starts

    def __post_init__(self) -> None:
        if self.kind not in SEGMENT_KINDS:
            raise ValueError(f"segment kind {self.kind!r}: use one of {', '.join(SEGMENT_KINDS)}")
        if self.trajectory.dof != self.limits.dof:
            raise ValueError(f"trajectory has {self.trajectory.dof} joints, limits {self.limits.dof}")


@dataclass(frozen=True)
class GripperEvent:
    """A Franka Hand command (libfranka Gripper::move / grasp), executed between motions."""

    action: str
    width: float
    speed: float
    force: float | None = None
    epsilon_inner: float = 0.005
    epsilon_outer: float = 0.005
    label: str = ""

    def __post_init__(self) -> None:
        if self.action not in GRIPPER_ACTIONS:
            raise ValueError(f"gripper action {self.action!r}: use one of {', '.join(GRIPPER_ACTIONS)}")

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": "gripper", "action": self.action, "width": self.width, "speed": self.speed}
        if self.action == "grasp":
            out.update(force=self.force, epsilon={"inner": self.epsilon_inner, "outer": self.epsilon_outer})
        if self.label:
            out["label"] = self.label
        return out


Event = MotionSegment | GripperEvent


def csv_header(dof: int) -> str:
    """``t,q1..qn,dq1..dqn,ddq1..ddqn``."""
    cols = ["t"] + [f"{p}{i}" for p in ("q", "dq", "ddq") for i in range(1, dof + 1)]
    return ",".join(cols)


def _segment_header(seg: MotionSegment, index: int) -> dict[str, Any]:
    tr = seg.trajectory
    return {
        "format": TRAJECTORY_FORMAT,
        "index": index,
        "kind": seg.kind,
        "label": seg.label,
        "timing": tr.timing,
        "requested_timing": tr.requested,
        "fallback_reason": tr.note,
        "dt": tr.dt,
        "samples": tr.samples,
        "duration": tr.duration,
        "speed_scale": seg.speed_scale,
        "accel_scale": seg.speed_scale**2 if seg.accel_scale is None else seg.accel_scale,
        "limits": seg.limits.to_dict(),
        "waypoints": np.asarray(tr.waypoints, dtype=float).tolist() if np.size(tr.waypoints) else [],
    }


def trajectory_to_csv(tr: TimedTrajectory) -> str:
    """The 1 kHz CSV text (header line, then one row per sample)."""
    buf = io.StringIO()
    buf.write(csv_header(tr.dof) + "\n")
    t = np.round(tr.t, 6)
    for k in range(tr.samples):
        row = [f"{t[k]:.3f}"] + [f"{v:.17g}" for v in tr.q[k]] + [f"{v:.12g}" for v in tr.dq[k]]
        row += [f"{v:.12g}" for v in tr.ddq[k]]
        buf.write(",".join(row) + "\n")
    return buf.getvalue()


def trajectory_to_json(seg: MotionSegment, index: int = 0) -> dict[str, Any]:
    """A JointTrajectory-shaped dict with a metadata header."""
    tr = seg.trajectory
    points = []
    for k in range(tr.samples):
        ns = k * round(tr.dt * 1e9)
        points.append({
            "positions": [float(f"{v:.17g}") for v in tr.q[k]],
            "velocities": [float(f"{v:.12g}") for v in tr.dq[k]],
            "accelerations": [float(f"{v:.12g}") for v in tr.ddq[k]],
            "time_from_start": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000},
        })
    return {"header": _segment_header(seg, index), "joint_names": list(seg.limits.names), "points": points}


def export_motion(
    events: Sequence[Event], out_dir: str | Path, metadata: dict[str, Any] | None = None,
    formats: Sequence[str] = EXPORT_FILE_FORMATS,
) -> Path:
    """Write every event's files (``formats``: csv and/or json) and ``manifest.json``; returns its path."""
    if not formats or set(formats) - set(EXPORT_FILE_FORMATS):
        raise ValueError(f"formats {list(formats)}: use csv and/or json")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    entries: list[dict[str, Any]] = []
    limits_used: dict[str, JointLimits] = {}
    for index, ev in enumerate(events):
        if isinstance(ev, GripperEvent):
            entries.append({"index": index, **ev.to_dict()})
            continue
        if ev.trajectory.samples < 2:
            raise ValueError(f"event {index} ({ev.kind} {ev.label!r}) is a zero-length motion: leave it out")
        stem = f"{index:03d}_{ev.kind}"
        files = {}
        if "json" in formats:
            files["json"] = write_json_atomic(out / f"{stem}.json", trajectory_to_json(ev, index), indent=None).name
        if "csv" in formats:
            files["csv"] = write_text_atomic(out / f"{stem}.csv", trajectory_to_csv(ev.trajectory)).name
        group = "base" if ev.kind == "base" else "arm"
        limits_used[group] = _loosest(limits_used.get(group), ev.limits)
        entry = {
            "index": index, "type": "base_trajectory" if group == "base" else "arm_trajectory",
            "kind": ev.kind, "label": ev.label, **files,
            "duration": ev.trajectory.duration, "samples": ev.trajectory.samples,
            "timing": ev.trajectory.timing, "fallback_reason": ev.trajectory.note,
            "speed_scale": ev.speed_scale,
        }
        if ev.accel_scale is not None:
            entry["accel_scale"] = ev.accel_scale
        if ev.concurrent_with is not None:
            entry["concurrent_with"] = ev.concurrent_with
            entry["offset_s"] = ev.offset_s
        entries.append(entry)
    scales = sorted({e["speed_scale"] for e in entries if "speed_scale" in e})
    manifest = {
        "format": EXPORT_FORMAT,
        "dt": DT,
        "speed_scale": scales[0] if len(scales) == 1 else scales,
        "limits": {group: lim.to_dict() for group, lim in limits_used.items()},
        "events": entries,
        "metadata": dict(metadata or {}),
    }
    return write_json_atomic(out / "manifest.json", manifest)


def _loosest(a: JointLimits | None, b: JointLimits) -> JointLimits:
    """Per joint the larger velocity, acceleration and jerk of two motions' limits (the robot's once
    one motion ran at them; a motion carrying a stack records slowed limits of its own)."""
    if a is None or a is b:
        return b
    return JointLimits(b.names, np.minimum(a.position_min, b.position_min), np.maximum(a.position_max, b.position_max),
                       np.maximum(a.velocity, b.velocity), np.maximum(a.acceleration, b.acceleration),
                       np.maximum(a.jerk, b.jerk), a.source if len(a.source) <= len(b.source) else b.source, b.wrap)
