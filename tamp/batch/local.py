"""The local backend: at most ``workers`` spawned processes, one per task, with per-task timeouts.

Each task gets a fresh ``spawn`` process (own PyBullet client, OMPL seeded once) that sends its
record back over a pipe and exits. A process that runs past its task's deadline is killed and
recorded ``timeout``; one that dies without a record is recorded ``error`` with its exit code.
A task is anything with ``id``, ``deadline_s`` and ``payload()`` (:class:`tamp.batch.jobs.Job`);
what runs it is a :class:`tamp.batch.jobs.JobKind` (``tamp run`` tasks by default, ``tamp bench``
scene chunks too).
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from multiprocessing import get_context
from multiprocessing.connection import Connection, wait
from typing import Any

from tamp.batch.jobs import RUN_TASKS, Job, JobKind


def _child(conn: Connection, target, payload: dict[str, Any]) -> None:
    conn.send(target(payload))
    conn.close()


@dataclass
class _Running:
    task: Job
    process: Any
    conn: Connection
    start: float

    def overdue(self, now: float) -> bool:
        limit = self.task.deadline_s
        return limit is not None and now - self.start > limit


def run_local(tasks: Sequence[Job], workers: int, kind: JobKind = RUN_TASKS) -> Iterator[Any]:
    """Yield each task's result as it finishes (order depends on timing; contents do not)."""
    ctx = get_context("spawn")
    pending = list(reversed(tasks))
    running: dict[Connection, _Running] = {}
    try:
        while pending or running:
            while pending and len(running) < workers:
                task = pending.pop()
                parent, child = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(child, kind.target, task.payload()), daemon=True)
                proc.start()
                child.close()
                running[parent] = _Running(task, proc, parent, time.monotonic())
            now = time.monotonic()
            deadlines = [r.start + r.task.deadline_s - now for r in running.values() if r.task.deadline_s is not None]
            timeout = max(0.0, min(deadlines)) + 0.01 if deadlines else None
            for conn in wait(list(running), timeout=timeout):
                r = running.pop(conn)
                try:
                    result = kind.parse(conn.recv())
                except Exception as exc:  # EOF: died without a result; or a truncated / unreadable message
                    r.process.join()
                    result = kind.failed(r.task, "error", f"worker process exited with code {r.process.exitcode} "
                                           f"without a result ({type(exc).__name__})", time.monotonic() - r.start)
                conn.close()
                r.process.join()
                yield result
            now = time.monotonic()
            for conn, r in list(running.items()):
                if r.overdue(now):
                    running.pop(conn)
                    r.process.kill()
                    r.process.join()
                    conn.close()
                    yield kind.failed(r.task, "timeout", f"ran past its timeout of {r.task.deadline_s:g} s and was "
                                        "killed", now - r.start)
    finally:  # interrupted (Ctrl-C, generator closed): leave no worker behind
        for r in running.values():
            r.process.kill()
            r.process.join()
            r.conn.close()
