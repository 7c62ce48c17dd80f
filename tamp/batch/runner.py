"""Run a batch: skip finished tasks (resume), run the rest on a backend, write each result atomically.

The manifest ``DIR/batch.json`` records the run settings; resuming with other settings is refused
(the results would mix two experiments). A tqdm bar on stderr shows done / failed / remaining and
throughput. Results are identical for any worker count or backend (tasks.task_seed).
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from tamp.atomic_write import write_json_atomic
from tamp.batch.tasks import (
    MANIFEST_FORMAT,
    BatchTask,
    RunSettings,
    TaskResult,
    load_results,
    save_result,
)
from tamp.errors import TampInputError

BACKENDS: tuple[str, ...] = ("local", "ray")


@dataclass(frozen=True)
class BatchOutcome:
    """What one ``run_batch`` call did: tasks skipped (already finished), run, failed, wall time, workers."""

    skipped: int
    ran: int
    failed: int
    wall_s: float
    workers: int

    @property
    def throughput_per_min(self) -> float:
        return 60.0 * self.ran / self.wall_s if self.wall_s > 0 else 0.0


def cap_workers(requested: int | None, n_tasks: int) -> int:
    """Workers actually used: at most the tasks to run and the machine's cores, at least 1."""
    cores = os.cpu_count() or 1
    return max(1, min(requested or cores, n_tasks or 1, cores))


def check_backend(backend: str, address: str | None) -> None:
    """``--backend`` / ``--address`` as ``tamp batch`` and ``tamp bench`` take them; bad ones are input errors."""
    if backend not in BACKENDS:
        raise TampInputError(f"--backend {backend!r}: use one of {', '.join(BACKENDS)}")
    if address and backend != "ray":
        raise TampInputError("--address: only with --backend ray")
    if backend == "ray":
        from tamp.batch.ray_backend import ray_available

        if not ray_available():
            raise TampInputError("--backend ray: ray is not installed; pip install -e '.[ray]' (or use --backend local)")


SETTING_FLAGS = {"planner": "--planner", "time_limit": "--time-limit", "timeout_s": "--timeout", "base_seed": "--seed",
                 "time_model": "--time-model"}


def _shown(value) -> str:
    if value is None:
        return "none"
    return "a fitted model" if isinstance(value, dict) else repr(value)


def _now(saved, now) -> str:
    return "another fitted model" if isinstance(saved, dict) and isinstance(now, dict) else _shown(now)


def check_manifest(out_dir: str | Path, settings: RunSettings, resume: bool) -> None:
    """Refuse to mix experiments: a folder with results needs --resume and the same settings."""
    path = Path(out_dir) / "batch.json"
    finished = len(list((Path(out_dir) / "tasks").glob("*.json"))) if (Path(out_dir) / "tasks").is_dir() else 0
    if not resume and (finished or path.exists()):
        raise TampInputError(f"--out {out_dir}: already holds a batch ({finished} finished task(s)); pass --resume "
                             "to continue it or choose another folder")
    if resume and path.exists():
        try:
            old = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise TampInputError(f"{path}: unreadable batch manifest ({exc}); choose another --out") from None
        saved, now = old.get("settings") or {}, settings.to_dict()
        if saved != now:
            differ = [k for k in now if saved.get(k) != now[k]] or sorted(set(saved) - set(now))
            what = ", ".join(f"{SETTING_FLAGS.get(k, k)} {_shown(saved.get(k))} (now {_now(saved.get(k), now.get(k))})"
                             for k in differ)
            raise TampInputError(f"--resume {out_dir}: the batch was started with {what}; "
                                 "use the same options or another --out")


def check_same_scenes(tasks: Sequence[BatchTask], previous: Sequence[TaskResult], out_dir: str | Path) -> None:
    """Refuse a resume whose scene file changed under a finished task's name (its record holds the scene it ran)."""
    now = {t.id: t for t in tasks}
    for r in previous:
        task = now.get(r.id)
        if task is not None and r.scene != task.scene:
            raise TampInputError(f"--resume {out_dir}: {task.scene_path} is not the scene task {r.id} ran (the file "
                                 "changed since); restore it, or use another --out for the new scenes")


def run_batch(tasks: Sequence[BatchTask], out_dir: str | Path, *, backend: str = "local", workers: int | None = None,
              address: str | None = None, resume: bool = False, retry_failed: bool = False,
              progress: bool = True) -> BatchOutcome:
    """Run every task not finished in ``out_dir`` and write its record as soon as it finishes."""
    from tqdm import tqdm

    check_backend(backend, address)
    settings = tasks[0].settings if tasks else RunSettings()
    check_manifest(out_dir, settings, resume)
    previous = load_results(out_dir) if resume else []
    check_same_scenes(tasks, previous, out_dir)
    listed = [t.id for t in tasks]  # a resume with more methods or scenes adds its tasks to the batch's
    listed += sorted({r.id for r in previous} - set(listed))
    write_json_atomic(Path(out_dir) / "batch.json", {"format": MANIFEST_FORMAT, "settings": settings.to_dict(),
                                                     "tasks": listed})
    done_ids = {r.id for r in previous if not (retry_failed and r.status != "ok")}
    todo = [t for t in tasks if t.id not in done_ids]
    n_workers = cap_workers(workers, len(todo))
    if backend == "ray":
        from tamp.batch.ray_backend import run_ray

        stream = run_ray(todo, n_workers, address)
    else:
        from tamp.batch.local import run_local

        stream = run_local(todo, n_workers)
    failed = 0
    t0 = time.monotonic()
    bar = tqdm(total=len(todo), desc="tasks", unit="task", file=sys.stderr, disable=not progress)
    try:
        for result in stream:
            save_result(out_dir, result)
            failed += result.status != "ok"
            n = bar.n + 1
            elapsed = time.monotonic() - t0
            bar.set_postfix_str(f"done {n - failed}, failed {failed}, left {len(todo) - n}, "
                                f"{60.0 * n / max(elapsed, 1e-9):.1f} tasks/min", refresh=False)
            bar.update(1)
    finally:
        stream.close()
        bar.close()
    return BatchOutcome(len(tasks) - len(todo), len(todo), failed, time.monotonic() - t0, n_workers)


def results_by_id(out_dir: str | Path) -> dict[str, TaskResult]:
    """The finished records of a batch folder, keyed by task id."""
    return {r.id: r for r in load_results(out_dir)}
