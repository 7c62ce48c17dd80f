"""The Ray backend: the same tasks as Ray remote calls, each in a fresh worker process.

``max_calls=1`` makes Ray start a new worker process per task (own PyBullet client, OMPL seeded
once), like the local pool, so results are equal. At most ``workers`` tasks are in flight so each
task's timeout starts when it is submitted to a free slot; a task past it is cancelled with
``force=True`` (its worker is killed) and recorded ``timeout``. Without ``address`` a local
single-node cluster is started on 127.0.0.1 and shut down afterwards.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator, Sequence
from typing import Any

from tamp.batch.jobs import RUN_TASKS, Job, JobKind
from tamp.errors import TampInputError


def ray_available() -> bool:
    """Whether the optional ``ray`` extra is installed."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _init(address: str | None, workers: int) -> bool:
    """Connect to ``address`` or start a local cluster; True when we started it (and must stop it)."""
    import ray

    if ray.is_initialized():
        return False
    env = {"env_vars": {"PYTHONPATH": os.environ["PYTHONPATH"]}} if os.environ.get("PYTHONPATH") else None
    if address:
        try:
            ray.init(address=address, log_to_driver=False, runtime_env=env)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise TampInputError(f"--address {address}: cannot connect to a Ray cluster ({exc}); start one with "
                                 "`ray start --head` (docs/batch.md)") from None
        return True
    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False, _node_ip_address="127.0.0.1",
             runtime_env=env)
    return True


def cluster_cpus() -> int:
    """CPUs the connected cluster offers (1 if it reports none)."""
    import ray

    return max(1, int(ray.cluster_resources().get("CPU", 1)))


def run_ray(tasks: Sequence[Job], workers: int, address: str | None = None, kind: JobKind = RUN_TASKS) -> Iterator[Any]:
    """Yield each task's result as it finishes, computed on the Ray cluster."""
    import ray

    started = _init(address, workers)
    workers = max(1, min(workers, cluster_cpus()))
    running: dict[Any, tuple[Job, float]] = {}
    try:
        remote = ray.remote(num_cpus=1, max_calls=1, max_retries=0)(kind.target)
        pending = list(reversed(tasks))
        while pending or running:
            while pending and len(running) < workers:
                task = pending.pop()
                running[remote.remote(task.payload())] = (task, time.monotonic())
            now = time.monotonic()
            deadlines = [s + t.deadline_s - now for t, s in running.values() if t.deadline_s is not None]
            timeout = max(0.0, min(deadlines)) + 0.01 if deadlines else None
            ready, _ = ray.wait(list(running), num_returns=1, timeout=timeout)
            for ref in ready:
                task, start = running.pop(ref)
                try:
                    yield kind.parse(ray.get(ref))
                except ray.exceptions.RayError as exc:
                    yield kind.failed(task, "error", f"ray task failed: {type(exc).__name__}: "
                                        f"{str(exc).splitlines()[0] if str(exc) else ''}", time.monotonic() - start)
            now = time.monotonic()
            for ref, (task, start) in list(running.items()):
                if task.deadline_s is not None and now - start > task.deadline_s:
                    running.pop(ref)
                    ray.cancel(ref, force=True)
                    yield kind.failed(task, "timeout", f"ran past its timeout of {task.deadline_s:g} s and was "
                                        "cancelled", now - start)
    finally:  # interrupted: cancel what is still in flight
        for ref in running:
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
