"""The task registry: job kind -> ``"module:function"`` (imported where the job runs).

A task function takes a :class:`~agents.runner.jobs.Job` and returns a JSON-able dict with at
least ``success`` (bool) and ``failure_reason`` (str or None). An optional warm-up function
runs once per worker process before its first job of that kind, untimed (numba JIT, caches).
Names rather than function objects keep the registry picklable and make a worker import only
what its jobs need.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from agents.runner.jobs import Job

TaskFn = Callable[[Job], dict[str, Any]]


class TaskUnavailable(RuntimeError):
    """A task kind is unknown, or its function cannot be imported on this install."""


@dataclass(frozen=True, slots=True)
class TaskSpec:
    """Where a task kind's functions live (``"module:function"``)."""

    run: str
    warm_up: str | None = None


_REGISTRY: dict[str, TaskSpec] = {
    "plan": TaskSpec("agents.runner.builtin:plan_task", "agents.runner.builtin:plan_warm_up"),
    "episode": TaskSpec("agents.runner.builtin:episode_task",
                        "agents.runner.builtin:plan_warm_up"),
    "train": TaskSpec("agents.runner.sweep:train_task"),
    "echo": TaskSpec("agents.runner.builtin:echo_task"),
}


def register_task(kind: str, run: str, warm_up: str | None = None) -> None:
    """Register (or replace) task ``kind``; ``run`` and ``warm_up`` are ``"module:function"``.

    Registration happens in the driver; jobs carry no functions, so a process or Ray worker
    resolves only the built-in kinds unless the registering module is imported there too.
    Use a module-level ``register_task`` call in the module that defines the task.
    """
    for name in (run, warm_up):
        if name is not None and ":" not in name:
            raise ValueError(f"task function must be 'module:function', got {name!r}")
    _REGISTRY[kind] = TaskSpec(run, warm_up)


def task_kinds() -> tuple[str, ...]:
    """The registered kinds."""
    return tuple(_REGISTRY)


def spec(kind: str) -> TaskSpec:
    """The :class:`TaskSpec` of ``kind``; raises TaskUnavailable for an unknown kind."""
    try:
        return _REGISTRY[kind]
    except KeyError:
        raise TaskUnavailable(f"unknown task kind {kind!r}; known: {sorted(_REGISTRY)}") from None


def resolve(name: str) -> Callable[..., Any]:
    """Import ``"module:function"``; raises TaskUnavailable naming what is missing."""
    module, _, attr = name.partition(":")
    try:
        fn = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as e:
        raise TaskUnavailable(f"task function {name} is not available: {e}") from None
    if not callable(fn):
        raise TaskUnavailable(f"task function {name} is not callable")
    return fn
