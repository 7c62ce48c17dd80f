"""Batch tasks and their result records: what one (scene, method) run is and what it produced.

A task carries the whole scene (so a Ray worker on another node needs no shared file system), the
method, the seed derived from the task id (scene and method, never the worker) and the run
options. A :class:`TaskResult` is written per task, atomically, as ``DIR/tasks/<id>.json``.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from tamp.atomic_write import write_json_atomic
from tamp.errors import TampInputError

RESULT_FORMAT = "tamp-batch-result/1"
MANIFEST_FORMAT = "tamp-batch/1"
Status = Literal["ok", "failed", "error", "timeout"]
STATUSES: tuple[str, ...] = ("ok", "failed", "error", "timeout")


def task_id(scene_key: str, method: str) -> str:
    """File-safe id of one (scene, method) pair."""
    return f"{scene_key}__{method}"


def task_seed(scene_key: str, method: str, base_seed: int = 0) -> int:
    """Seed for grouping and OMPL, from scene and method only: equal for any worker count or backend."""
    digest = hashlib.sha256(f"{base_seed}:{scene_key}:{method}".encode()).digest()
    return int.from_bytes(digest[:4], "big") % (2**31 - 2)  # OMPL is seeded with seed + 1: positive, < 2^31


@dataclass(frozen=True)
class RunSettings:
    """Options shared by every task of a batch (recorded in the manifest; resume requires equal ones)."""

    planner: str = "RRTConnect"
    time_limit: float = 1.0
    timeout_s: float | None = None
    base_seed: int = 0
    time_model: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"planner": self.planner, "time_limit": self.time_limit, "timeout_s": self.timeout_s,
                "base_seed": self.base_seed, "time_model": self.time_model}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> RunSettings:
        return RunSettings(d.get("planner", "RRTConnect"), float(d.get("time_limit", 1.0)), d.get("timeout_s"),
                           int(d.get("base_seed", 0)), d.get("time_model"))


@dataclass(frozen=True)
class BatchTask:
    """One (scene, method) run: ``scene`` is the tamp-scene/1 dict, ``key`` its file stem."""

    key: str
    scene_path: str
    scene: dict[str, Any]
    method: str
    seed: int
    settings: RunSettings = field(default_factory=RunSettings)
    timeout_s: float | None = None  # per-task override of settings.timeout_s

    @property
    def id(self) -> str:
        return task_id(self.key, self.method)

    @property
    def deadline_s(self) -> float | None:
        return self.timeout_s if self.timeout_s is not None else self.settings.timeout_s

    def payload(self) -> dict[str, Any]:
        """Everything a worker needs, as plain data (picklable, JSON-able)."""
        return {"id": self.id, "key": self.key, "scene_path": self.scene_path, "scene": self.scene,
                "method": self.method, "seed": self.seed, "settings": self.settings.to_dict()}


def make_tasks(scenes: Iterable[tuple[str, dict[str, Any]]], methods: Iterable[str],
               settings: RunSettings) -> list[BatchTask]:
    """Tasks for every (scene, method) pair, scenes outer, methods inner; ``scenes``: (path, scene dict)."""
    methods = list(methods)
    out = []
    for path, scene in scenes:
        key = Path(path).stem
        for m in methods:
            out.append(BatchTask(key, str(path), scene, m, task_seed(key, m, settings.base_seed), settings))
    return out


@dataclass(frozen=True)
class TaskResult:
    """What one task produced: status, the reason when not ok, the ExecutionReport dict, wall time."""

    id: str
    key: str
    scene_path: str
    method: str
    seed: int
    status: Status
    reason: str
    report: dict[str, Any] | None
    scene: dict[str, Any]
    wall_s: float
    log_tail: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"format": RESULT_FORMAT, "id": self.id, "key": self.key, "scene_path": self.scene_path,
                "method": self.method, "seed": self.seed, "status": self.status, "reason": self.reason,
                "wall_s": self.wall_s, "report": self.report, "scene": self.scene, "log_tail": self.log_tail}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> TaskResult:
        if d.get("format") != RESULT_FORMAT:
            raise ValueError(f"expected format {RESULT_FORMAT!r}, got {d.get('format')!r}")
        if d["status"] not in STATUSES:
            raise ValueError(f"unknown status {d['status']!r}")
        return TaskResult(d["id"], d["key"], d["scene_path"], d["method"], int(d["seed"]), d["status"],
                          d.get("reason", ""), d.get("report"), d["scene"], float(d["wall_s"]),
                          d.get("log_tail", ""))

    def deterministic_dict(self) -> dict[str, Any]:
        """The record without wall-clock fields and logs: equal for any worker count or backend."""
        out = self.to_dict()
        for k in ("wall_s", "log_tail"):
            out.pop(k)
        if out["report"] is not None:
            out["report"] = {k: v for k, v in out["report"].items() if k != "wall"}
        return out


def failed_result(task: BatchTask, status: Status, reason: str, wall_s: float, log_tail: str = "") -> TaskResult:
    """A record for a task that raised, crashed or ran past its timeout."""
    return TaskResult(task.id, task.key, task.scene_path, task.method, task.seed, status, reason, None,
                      task.scene, wall_s, log_tail)


def result_path(out_dir: str | Path, tid: str) -> Path:
    return Path(out_dir) / "tasks" / f"{tid}.json"


def save_result(out_dir: str | Path, result: TaskResult) -> Path:
    """Write one task's record atomically (a killed batch never leaves a half-written result)."""
    return write_json_atomic(result_path(out_dir, result.id), result.to_dict(), indent=None)


def load_results(out_dir: str | Path) -> list[TaskResult]:
    """Every finished task's record in ``out_dir``, sorted by id."""
    folder = Path(out_dir) / "tasks"
    if not folder.is_dir():
        return []
    return [read_result(p) for p in sorted(folder.glob("*.json"))]


def read_result(path: Path) -> TaskResult:
    """One record file; an unreadable one is a TampInputError naming the file."""
    try:
        return TaskResult.from_dict(json.loads(path.read_text()))
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:  # AttributeError: JSON not an object
        raise TampInputError(f"{path}: unreadable batch result ({exc}); delete it (a batch --resume then runs "
                             "that task again)") from None


def collect_results(paths: Iterable[str | Path]) -> list[TaskResult]:
    """Records from batch folders (``DIR/tasks/*.json``) and single result files, in the given order."""
    out: list[TaskResult] = []
    for p in map(Path, paths):
        out.extend(load_results(p) if p.is_dir() else [read_result(p)])
    return out
