"""Read an export folder's ``manifest.json`` (written by :mod:`tamp.motion.export`) into typed entries.

Only the structure is checked here (types, fields, file names inside the folder); whether the
events make one continuous program is :mod:`tamp.motion.run_check`'s job.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tamp.errors import TampInputError
from tamp.motion.export import EXPORT_FORMAT, GRIPPER_ACTIONS, SEGMENT_KINDS, GripperEvent
from tamp.motion.trajectory import DT

MANIFEST_NAME = "manifest.json"
MOTION_TYPES = {"arm_trajectory": "arm", "base_trajectory": "base"}


@dataclass(frozen=True)
class MotionEntry:
    """A motion event: which group moves, and its files (paths inside the run folder)."""

    index: int
    group: str
    kind: str
    label: str
    csv: Path | None
    json: Path | None
    samples: int | None
    duration: float | None
    timing: str
    speed_scale: float
    concurrent_with: int | None = None
    offset_s: float = 0.0  # with concurrent_with: the start after that motion's start (s)


@dataclass(frozen=True)
class GripperEntry:
    """A gripper event, executed between motions."""

    index: int
    event: GripperEvent

    @property
    def label(self) -> str:
        return self.event.label


Entry = MotionEntry | GripperEntry


@dataclass(frozen=True)
class RunManifest:
    """An export folder's manifest: the events in listed order plus the run's metadata."""

    run_dir: Path
    events: tuple[Entry, ...]
    metadata: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)

    @property
    def path(self) -> Path:
        return self.run_dir / MANIFEST_NAME

    def motions(self) -> list[MotionEntry]:
        return [e for e in self.events if isinstance(e, MotionEntry)]


def _number(d: dict[str, Any], key: str, where: str, default: float | None = None) -> float:
    val = d.get(key, default)
    if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
        raise TampInputError(f"{where}: '{key}' must be a finite number, got {val!r}")
    return float(val)


def _file(d: dict[str, Any], key: str, run_dir: Path, where: str) -> Path | None:
    name = d.get(key)
    if name is None:
        return None
    if not isinstance(name, str) or not name or Path(name).name != name:
        raise TampInputError(f"{where}: '{key}' must be a file name inside the run folder, got {name!r}")
    return run_dir / name


def _motion(d: dict[str, Any], group: str, run_dir: Path, where: str) -> MotionEntry:
    kind = d.get("kind")
    if kind not in SEGMENT_KINDS:
        raise TampInputError(f"{where}: kind {kind!r}: use one of {', '.join(SEGMENT_KINDS)}")
    csv, js = _file(d, "csv", run_dir, where), _file(d, "json", run_dir, where)
    if csv is None and js is None:
        raise TampInputError(f"{where}: a motion needs a 'csv' or 'json' file")
    samples = d.get("samples")
    if samples is not None and (isinstance(samples, bool) or not isinstance(samples, int)):
        raise TampInputError(f"{where}: 'samples' must be a whole number, got {samples!r}")
    duration = _number(d, "duration", where) if "duration" in d else None
    conc = d.get("concurrent_with")
    if conc is not None and (isinstance(conc, bool) or not isinstance(conc, int)):
        raise TampInputError(f"{where}: 'concurrent_with' must be an event index, got {conc!r}")
    offset = _number(d, "offset_s", where, 0.0)
    if offset < 0.0 or (offset > 0.0 and conc is None):
        raise TampInputError(f"{where}: 'offset_s' {offset:g} must be >= 0 and needs 'concurrent_with'")
    return MotionEntry(
        int(d["index"]), group, kind, str(d.get("label", "")), csv, js, samples, duration,
        str(d.get("timing", "")), _number(d, "speed_scale", where, 1.0), conc, offset,
    )


def _gripper(d: dict[str, Any], where: str) -> GripperEntry:
    action = d.get("action")
    if action not in GRIPPER_ACTIONS:
        raise TampInputError(f"{where}: gripper action {action!r}: use one of {', '.join(GRIPPER_ACTIONS)}")
    eps = d.get("epsilon") or {}
    if not isinstance(eps, dict):
        raise TampInputError(f"{where}: 'epsilon' must be {{'inner', 'outer'}}")
    force = _number(d, "force", where) if action == "grasp" else None
    event = GripperEvent(
        action, _number(d, "width", where), _number(d, "speed", where), force,
        _number(eps, "inner", where, 0.005), _number(eps, "outer", where, 0.005), str(d.get("label", "")),
    )
    return GripperEntry(int(d["index"]), event)


def read_manifest(run_dir: str | Path) -> RunManifest:
    """Read ``run_dir/manifest.json``; malformed input raises TampInputError naming the event."""
    root = Path(run_dir)
    if not root.is_dir():
        what = "is a file, not an export folder" if root.exists() else "no such export folder"
        raise TampInputError(f"{root}: {what}; pass the folder `tamp run --export DIR` wrote")
    path = root / MANIFEST_NAME
    if not path.is_file():
        raise TampInputError(f"{path}: missing; pass the folder `tamp run --export DIR` wrote")
    try:
        data = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TampInputError(f"{path}: not a readable JSON manifest ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != EXPORT_FORMAT:
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise TampInputError(f"{path}: format {found!r}, expected {EXPORT_FORMAT!r}")
    if "dt" in data and (not isinstance(data["dt"], (int, float)) or abs(data["dt"] - DT) > 1e-12):
        raise TampInputError(f"{path}: dt {data['dt']!r}, expected {DT}")
    raw_events = data.get("events")
    if not isinstance(raw_events, list):
        raise TampInputError(f"{path}: 'events' must be a list")
    events: list[Entry] = []
    for pos, d in enumerate(raw_events):
        where = f"{path}: event at position {pos}"
        if not isinstance(d, dict):
            raise TampInputError(f"{where}: must be an object")
        idx = d.get("index")
        if isinstance(idx, bool) or not isinstance(idx, int):
            raise TampInputError(f"{where}: 'index' must be a whole number, got {idx!r}")
        kind = d.get("type")
        if kind in MOTION_TYPES:
            events.append(_motion(d, MOTION_TYPES[kind], root, where))
        elif kind == "gripper":
            events.append(_gripper(d, where))
        else:
            raise TampInputError(f"{where}: type {kind!r}: use arm_trajectory, base_trajectory or gripper")
    meta = data.get("metadata") or {}
    return RunManifest(root, tuple(events), dict(meta) if isinstance(meta, dict) else {}, data)
