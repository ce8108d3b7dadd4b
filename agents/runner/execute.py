"""Run one job where it lands (this process, a pool worker or a Ray worker) into a record."""

from __future__ import annotations

import logging
import time
import traceback
from datetime import datetime, timezone
from typing import Any

from agents.runner import provenance
from agents.runner.jobs import Job
from agents.runner.tasks import TaskSpec, TaskUnavailable, resolve

log = logging.getLogger(__name__)
_WARM: set[str] = set()


def _warm(spec: TaskSpec) -> None:
    if spec.warm_up is not None and spec.warm_up not in _WARM:
        resolve(spec.warm_up)()
        _WARM.add(spec.warm_up)


def execute(spec: TaskSpec, job: Job) -> dict[str, Any]:
    """Run ``job`` with the task ``spec`` names and return its full record.

    The record is the task's fields first (as the task orders them), then the job's
    description (kind, key, index, seed, instance, settings), the job's wall and CPU time
    (this process's CPU time, which load on a shared machine inflates far less), the finish
    time and this machine (CPU, cores, load); the driver adds version and git commit.

    A task that raises becomes a failed record (``failure_reason`` ``"error: Type: msg"``,
    the traceback under ``error_traceback``), so one bad job does not end a run.
    A missing task function (:class:`TaskUnavailable`) is re-raised: every job would fail.
    """
    _warm(spec)
    fn = resolve(spec.run)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        result = dict(fn(job))
    except TaskUnavailable:
        raise
    except Exception as e:  # noqa: BLE001 - recorded, the run goes on
        log.warning("job %s (%s #%d) failed: %s", job.key, job.kind, job.index, e)
        result = {"success": False, "failure_reason": f"error: {type(e).__name__}: {e}",
                  "error_traceback": traceback.format_exc(limit=8)}
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    result.setdefault("failure_reason", None if result.get("success") else "unknown")
    described = {k: v for k, v in job.describe().items() if k not in result}
    return {**result, **described, "job_wall_time_s": wall, "job_cpu_time_s": cpu,
            "finished_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "machine": provenance.machine()}
