"""What the batch backends run: a job (``id``, ``deadline_s``, ``payload()``) and the kind of job.

A :class:`JobKind` names the module-level function a worker process calls on the payload (it must
be picklable by reference, for ``spawn`` and for Ray), how the parent reads the returned dict, and
the record of a job that crashed or ran past its deadline. ``tamp batch`` runs :data:`RUN_TASKS`
(one ``tamp run`` per scene and method); ``tamp bench`` runs chunks of scenes through the same
backends (tamp.bench.BenchChunk).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from tamp.batch.tasks import TaskResult, failed_result
from tamp.batch.worker import run_task


class Job(Protocol):
    """One unit of work: a stable id, an optional timeout and the payload its worker receives."""

    @property
    def id(self) -> str: ...

    @property
    def deadline_s(self) -> float | None: ...

    def payload(self) -> dict[str, Any]: ...


@dataclass(frozen=True)
class JobKind:
    """``target(payload) -> dict`` runs in the worker; ``parse(dict)`` and ``failed(job, status,
    reason, wall_s)`` build the results the backend yields."""

    target: Callable[[dict[str, Any]], dict[str, Any]]
    parse: Callable[[dict[str, Any]], Any]
    failed: Callable[[Any, str, str, float], Any]


RUN_TASKS = JobKind(run_task, TaskResult.from_dict, failed_result)
