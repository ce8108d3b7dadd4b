"""``run_jobs``: check the output, skip finished jobs, run the rest, stream, rename."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.runner import provenance
from agents.runner.backends import check_workers, run_on
from agents.runner.jobs import Job
from agents.runner.output import OutputError, Sink, check_out_path, part_path, read_records
from agents.runner.tasks import spec

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunSummary:
    """What a run did.

    Attributes:
        out: The file holding the records (``OUT``, or ``OUT.part`` if interrupted).
        records: Every job's record, in job order (resumed ones included).
        n_jobs: Jobs asked for.
        n_resumed: Jobs found finished in the output and skipped.
        n_ran: Jobs run now.
        wall_time_s: Wall-clock time of this call [s].
        complete: Whether every job has a record.
    """

    out: Path
    records: list[dict[str, Any]] = field(repr=False)
    n_jobs: int
    n_resumed: int
    n_ran: int
    wall_time_s: float
    complete: bool

    @property
    def n_failed(self) -> int:
        """Records with ``success`` false."""
        return sum(not r.get("success") for r in self.records)


class RunInterrupted(Exception):
    """The run was interrupted (Ctrl-C); what finished is kept in ``summary.out``."""

    def __init__(self, summary: RunSummary) -> None:
        super().__init__(f"interrupted after {len(summary.records)} of {summary.n_jobs} jobs; "
                         f"finished records kept in {summary.out} (rerun with --resume)")
        self.summary = summary


def _finished(out: Path, jobs: Sequence[Job]) -> dict[str, dict[str, Any]]:
    """Records in ``OUT`` and ``OUT.part`` whose key is one of ``jobs`` (resume)."""
    keys = {j.key for j in jobs}
    done: dict[str, dict[str, Any]] = {}
    foreign = 0
    for path in (out, part_path(out)):
        if path.is_file():
            for rec in read_records(path):
                if rec.get("key") in keys:
                    done[rec["key"]] = rec
                else:
                    foreign += 1
    if foreign:
        raise OutputError(f"--resume: {foreign} record(s) in {out} come from other jobs "
                          f"(other settings, files or seeds); use --force or another --out")
    return done


def run_jobs(jobs: Sequence[Job], out: str | Path, backend: str = "process",
             workers: int = 1, resume: bool = False, force: bool = False,
             on_record: Callable[[dict[str, Any]], None] | None = None,
             runtime_env: dict[str, Any] | None = None) -> RunSummary:
    """Run ``jobs`` and stream their records to ``out`` (see the package docstring).

    Args:
        jobs: What to run; keys must be unique.
        out: JSON-lines output file.
        backend: ``"process"`` or ``"ray"``.
        workers: Parallel workers (1 runs in this process for ``process``).
        resume: Skip jobs already recorded in ``out`` / ``out.part``.
        force: Replace an existing ``out`` (only once the new run completes).
        on_record: Called in the driver with every new record (progress).
        runtime_env: Ray ``runtime_env`` for a cluster.

    Returns:
        The summary; ``summary.records`` are in job order.

    Raises:
        OutputError: ``out`` is unusable, or ``resume`` finds records of other jobs.
        ValueError: No jobs, duplicate jobs, or a bad worker count.
        RunInterrupted: On KeyboardInterrupt; finished records stay in ``out.part``.
    """
    t0 = time.perf_counter()
    path = check_out_path(out, resume, force)
    _check_jobs(jobs, backend, workers)
    done = _finished(path, jobs) if resume else {}
    todo = [j for j in jobs if j.key not in done]
    sink = Sink(path, [done[j.key] for j in jobs if j.key in done])
    code = provenance.code()
    fresh: dict[str, dict[str, Any]] = {}
    try:
        for rec in run_on(backend, [(spec(j.kind), j) for j in todo], workers, runtime_env):
            rec = {**rec, **code}
            sink.write(rec)
            fresh[rec["key"]] = rec
            if on_record is not None:
                on_record(rec)
    except KeyboardInterrupt:
        summary = _summary(sink.close(complete=False), jobs, done, fresh, t0)
        raise RunInterrupted(summary) from None
    except BaseException:
        sink.close(complete=False)
        raise
    return _summary(sink.close(complete=True), jobs, done, fresh, t0)


def _check_jobs(jobs: Sequence[Job], backend: str, workers: int) -> None:
    if not jobs:
        raise ValueError("no jobs to run")
    if len({j.key for j in jobs}) != len(jobs):
        raise ValueError("duplicate jobs (same kind, settings, index, seed and instance)")
    check_workers(workers, backend)
    for kind in {j.kind for j in jobs}:
        spec(kind)


def _summary(out: Path, jobs: Sequence[Job], done: dict[str, dict[str, Any]],
             fresh: dict[str, dict[str, Any]], t0: float) -> RunSummary:
    both = {**done, **fresh}
    records = [both[j.key] for j in jobs if j.key in both]
    return RunSummary(out, records, len(jobs), len(done), len(fresh),
                      time.perf_counter() - t0, len(records) == len(jobs))
