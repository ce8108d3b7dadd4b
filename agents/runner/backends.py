"""Where jobs run: this process, a process pool, or Ray (a local one or ``RAY_ADDRESS``).

Each backend maps :func:`agents.runner.execute.execute` over ``(spec, job)`` pairs and yields
records in completion order. Workers ignore SIGINT: the driver alone handles Ctrl-C, stops
the pool and keeps what finished.
"""

from __future__ import annotations

import logging
import os
import signal
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from agents.runner.execute import execute
from agents.runner.jobs import Job
from agents.runner.provenance import usable_cores
from agents.runner.tasks import TaskSpec

log = logging.getLogger(__name__)

BACKENDS = ("process", "ray")
#: Upper bound on Ray workers when joining a cluster (checked against its CPUs at start).
MAX_RAY_WORKERS = 4096
Work = Sequence[tuple[TaskSpec, Job]]


def max_workers(backend: str) -> int:
    """The most workers ``backend`` accepts here: the usable cores for local ones."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "ray" and os.environ.get("RAY_ADDRESS"):
        return MAX_RAY_WORKERS
    return usable_cores()


def check_workers(workers: int, backend: str) -> None:
    """Raise ValueError unless ``1 <= workers <= max_workers(backend)``."""
    top = max_workers(backend)
    if not 1 <= workers <= top:
        raise ValueError(f"--workers must be in 1..{top} for the {backend} backend here "
                         f"({usable_cores()} usable cores), got {workers}")


def _worker_init() -> None:
    """Workers leave Ctrl-C to the driver and die on the driver's SIGTERM."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _execute_pair(pair: tuple[TaskSpec, Job]) -> dict[str, Any]:
    return execute(*pair)


def run_serial(work: Work) -> Iterator[dict[str, Any]]:
    """Run in this process, in order."""
    for spec, job in work:
        yield execute(spec, job)


def run_processes(work: Work, workers: int) -> Iterator[dict[str, Any]]:
    """Run on a process pool of ``workers``; at most ``2 * workers`` jobs are queued."""
    if workers == 1:
        yield from run_serial(work)
        return
    pool = ProcessPoolExecutor(workers, initializer=_worker_init)
    todo, running = list(reversed(work)), set[Future[dict[str, Any]]]()
    try:
        while todo or running:
            while todo and len(running) < 2 * workers:
                running.add(pool.submit(_execute_pair, todo.pop()))
            done, running = wait(running, return_when=FIRST_COMPLETED)
            for fut in done:
                yield fut.result()
    finally:
        _stop(pool, running)


def _stop(pool: ProcessPoolExecutor, running: set[Future[dict[str, Any]]]) -> None:
    for fut in running:
        fut.cancel()
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    if running:
        for p in procs:
            p.terminate()
    for p in procs:
        p.join(timeout=5)


def run_ray(work: Work, workers: int, runtime_env: dict[str, Any] | None = None
            ) -> Iterator[dict[str, Any]]:
    """Run as Ray tasks, ``workers`` in flight (joins ``RAY_ADDRESS`` if set)."""
    from agents.runner import ray_backend

    yield from ray_backend.run(work, workers, runtime_env)


def run_on(backend: str, work: Work, workers: int,
           runtime_env: dict[str, Any] | None = None) -> Iterator[dict[str, Any]]:
    """Dispatch to the named backend."""
    if backend == "ray":
        return run_ray(work, workers, runtime_env)
    return run_processes(work, workers)
