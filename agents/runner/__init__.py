"""The experiment runner under ``bench``, ``eval``, ``collect`` and training sweeps.

A :class:`Job` is (task kind, settings, index, seed, instance file). :func:`run_jobs` runs a
list of jobs on a backend (``process`` pool or ``ray``), streams one self-describing JSON line
per finished job to ``OUT.part`` (in completion order, each line written whole and fsynced)
and renames it to ``OUT`` when every job is done. ``resume`` skips the jobs already in the
output; an interrupt keeps what finished in ``OUT.part`` and raises :class:`RunInterrupted`.

Task kinds are looked up in a registry of ``"module:function"`` names (:mod:`.tasks`), so a
worker process or a Ray worker imports only what its job needs. This package owns the job
model, the registry, records and provenance, output files, backends and summaries; it never
prints.
"""

from __future__ import annotations

from agents.runner.jobs import InstanceRef, Job, instance_ref
from agents.runner.output import OutputError, check_out_path, read_records
from agents.runner.run import RunInterrupted, RunSummary, run_jobs
from agents.runner.tasks import TaskUnavailable, register_task, task_kinds

__all__ = ["InstanceRef", "Job", "OutputError", "RunInterrupted", "RunSummary",
           "TaskUnavailable", "check_out_path", "instance_ref", "read_records",
           "register_task", "run_jobs", "task_kinds"]
