"""Training sweeps: one ``train`` job per (hyperparameter combination, seed), each an SB3 run.

The training itself is ``agents.rl.train.train`` (owned by the RL work); this module only
knows it by name. It is called with the job's settings as keyword arguments plus ``seed``
and ``out_dir`` (a folder per trial, named by the job key, so a rerun of a trial can pick up
its own checkpoints); arguments it does not take are refused up front. It returns a
JSON-able dict of metrics, which becomes the record. Where the function is missing,
:func:`check_trainer` raises :class:`TaskUnavailable` naming it before anything runs.
Resuming a sweep skips the finished trials (``run_jobs(..., resume=True)``).
"""

from __future__ import annotations

import inspect
import itertools
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from agents.runner.jobs import Job, jsonable
from agents.runner.tasks import TaskUnavailable, resolve

TRAINER = "agents.rl.train:train"


def trainer() -> Callable[..., Any]:
    """``agents.rl.train.train``, or TaskUnavailable saying it is not on this install."""
    try:
        return resolve(TRAINER)
    except TaskUnavailable:
        raise TaskUnavailable(f"training sweeps need {TRAINER.replace(':', '.')}(), which "
                              f"this install does not have (the RL package provides it)"
                              ) from None


def check_trainer(settings: Mapping[str, Any]) -> None:
    """Raise TaskUnavailable or ValueError unless the trainer takes these settings."""
    params = inspect.signature(trainer()).parameters
    if any(p.kind is p.VAR_KEYWORD for p in params.values()):
        return
    unknown = sorted(set(settings) - set(params) - {"out_root"})
    if unknown:
        raise ValueError(f"{TRAINER} takes no argument(s) {unknown}; it takes "
                         f"{sorted(params)}")


def sweep_jobs(grid: Mapping[str, Sequence[Any]], seeds: Sequence[int],
               base: Mapping[str, Any] | None = None, out_root: str | Path = "runs/sweep"
               ) -> list[Job]:
    """One job per point of the ``grid`` (product of its value lists) and seed.

    Args:
        grid: Hyperparameter -> values to try.
        seeds: Seeds per point.
        base: Settings common to all trials (env id, timesteps, ...).
        out_root: Folder under which each trial gets ``<key>/``.
    """
    names = list(grid)
    jobs = []
    for n, values in enumerate(itertools.product(*(grid[k] for k in names))):
        settings = jsonable({**(base or {}), **dict(zip(names, values, strict=True))})
        settings["out_root"] = str(out_root)
        jobs += [Job("train", settings, n, int(s)) for s in seeds]
    return jobs


def train_task(job: Job) -> dict[str, Any]:
    """Run one trial: ``train(**settings, seed=..., out_dir=...)``; its metrics are the record."""
    fn = trainer()
    settings = dict(job.settings)
    out_dir = Path(settings.pop("out_root", "runs/sweep")) / job.key
    params = inspect.signature(fn).parameters
    kwargs: dict[str, Any] = dict(settings)
    takes_any = any(p.kind is p.VAR_KEYWORD for p in params.values())
    if "seed" in params or takes_any:
        kwargs["seed"] = job.seed
    if "out_dir" in params or takes_any:
        out_dir.mkdir(parents=True, exist_ok=True)
        kwargs["out_dir"] = str(out_dir)
    result = fn(**kwargs)
    metrics = dict(result) if isinstance(result, Mapping) else {"result": result}
    metrics.setdefault("success", True)
    return {"out_dir": str(out_dir), **jsonable(metrics)}
