"""The Ray backend: each job is a Ray Core task (``num_cpus=1``), ``workers`` in flight.

``ray.init`` joins the cluster in ``RAY_ADDRESS`` when it is set; otherwise it starts a local
Ray with ``workers`` CPUs. A local Ray's workers see this source tree through
``PYTHONPATH``; on a cluster, pass a ``runtime_env`` (``working_dir`` or ``pip``) so the
package reaches the workers (docs/runner.md).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from agents.runner.execute import execute
from agents.runner.jobs import Job
from agents.runner.tasks import TaskSpec

log = logging.getLogger(__name__)
_ROOT = Path(__file__).resolve().parents[2]


def _init(workers: int, runtime_env: dict[str, Any] | None) -> Any:
    try:
        import ray
    except ImportError:
        raise RuntimeError("the ray backend needs Ray: pip install 'relopush[ray]'") from None
    if ray.is_initialized():
        return ray
    address = os.environ.get("RAY_ADDRESS") or None
    env = dict(runtime_env or {})
    if address is None and "working_dir" not in env and "py_modules" not in env:
        env_vars = {"PYTHONPATH": os.pathsep.join(
            p for p in (str(_ROOT), os.environ.get("PYTHONPATH", "")) if p)}
        env["env_vars"] = {**env_vars, **env.get("env_vars", {})}
    kwargs: dict[str, Any] = {"runtime_env": env, "log_to_driver": False,
                              "include_dashboard": False, "logging_level": logging.WARNING}
    if address is None:
        kwargs["num_cpus"] = workers
    ray.init(address=address, **kwargs)
    cpus = ray.cluster_resources().get("CPU", 0)
    if workers > cpus:
        log.warning("%d Ray workers asked, the cluster has %s CPUs", workers, cpus)
    return ray


def run(work: Sequence[tuple[TaskSpec, Job]], workers: int,
        runtime_env: dict[str, Any] | None = None) -> Iterator[dict[str, Any]]:
    """Yield records in completion order; cancels what is in flight when closed early."""
    import_ok = _ray_initialized()
    ray = _init(workers, runtime_env)
    remote = ray.remote(num_cpus=1, max_retries=0)(execute)
    todo, running = list(reversed(work)), list[Any]()
    try:
        while todo or running:
            while todo and len(running) < workers:
                running.append(remote.remote(*todo.pop()))
            done, running = ray.wait(running, num_returns=1)
            for ref in done:
                yield ray.get(ref)
    finally:
        for ref in running:
            ray.cancel(ref, force=True)
        if not import_ok:
            ray.shutdown()


def _ray_initialized() -> bool:
    try:
        import ray
    except ImportError:
        return False
    return bool(ray.is_initialized())
