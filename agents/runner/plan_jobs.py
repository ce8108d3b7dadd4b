"""Benchmark logic behind ``relopush bench`` / ``relopush plan`` (no printing here).

One :class:`BenchJob` = one instance line x one planner. :func:`run_job` plans, validates
(an invalid plan counts as a failure) and returns the JSON record with exactly the fields of
issue 3; :func:`summarize` aggregates records like the paper's Tables I and II (means and
population standard deviations over successes, success rate over all).
"""

from __future__ import annotations

import math
import os
import platform
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from planners import make_planner
from planners.certificate import Certificate, Certifier
from planners.config import PlannerConfig
from planners.plan import Plan, PlanFailure
from planners.validate import validate_plan
from relopush_gym.specs import Workspace
from relopush_gym.tasks.instances import PAPER_FILES, load_instances, paper_instance_path
from relopush_gym.tasks.scenario import Scenario, fit_goals

RECORD_FIELDS = ("instance_file", "index", "planner", "success", "failure_reason",
                 "failure_class", "planning_time_s", "total_length_m", "push_length_m",
                 "n_prerelocations", "n_blocker_removals")


@dataclass(frozen=True, slots=True)
class BenchJob:
    """One planning run: instance file (path or m2..m8), line index, planner, settings."""

    instance_file: str
    index: int
    planner: str
    workspace: tuple[float, float] = (4.0, 5.2)
    time_budget_s: float = 10.0
    paper_mode: bool = False


def resolve_instances(name: str) -> Path:
    """A path for ``name``: an existing file, or a bundled paper file (``m3``, ``data_4o.txt``)."""
    if name in PAPER_FILES:
        return paper_instance_path(name)
    by_file = {v: k for k, v in PAPER_FILES.items()}
    path = Path(name)
    if not path.exists() and path.name in by_file:
        return paper_instance_path(by_file[path.name])
    if not path.exists():
        raise FileNotFoundError(f"instance file {name!r} not found (or use m2..m8)")
    return path


def parse_workspace(text: str) -> tuple[float, float]:
    """``"4x5.2"`` -> ``(4.0, 5.2)``; raises ValueError naming the bad text."""
    try:
        w, h = (float(v) for v in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"workspace must look like 4x5.2, got {text!r}") from None
    Workspace(w, h)
    return w, h


@lru_cache(maxsize=32)
def load_scenarios(name: str, workspace: tuple[float, float]) -> tuple[Scenario, ...]:
    """Every instance of ``name`` in ``workspace``, goals fitted inside the walls (cached)."""
    ws = Workspace(*workspace)
    return tuple(fit_goals(s) for s in load_instances(resolve_instances(name), workspace=ws))


@lru_cache(maxsize=16)
def _planner(name: str, config: PlannerConfig) -> Any:
    return make_planner(name, config)


@lru_cache(maxsize=4)
def _certifier(config: PlannerConfig) -> Certifier:
    return Certifier(config)


def certify_failure(job: BenchJob, scenario: Scenario) -> Certificate:
    """The certificate of a failed job: provably infeasible or a planner failure.

    It always uses the default (improved) ReloPush settings, also for paper-mode jobs.
    """
    return _certifier(PlannerConfig(time_budget_s=job.time_budget_s)).certify(scenario)


def plan_job(job: BenchJob) -> tuple[Scenario, Plan | PlanFailure, list[str]]:
    """Plan one job; returns the scenario, the result and the validation problems."""
    scenarios = load_scenarios(job.instance_file, job.workspace)
    if not 0 <= job.index < len(scenarios):
        raise IndexError(f"index {job.index} out of range 0..{len(scenarios) - 1} "
                         f"for {job.instance_file}")
    scenario = scenarios[job.index]
    config = PlannerConfig(time_budget_s=job.time_budget_s, paper_mode=job.paper_mode)
    result = _planner(job.planner, config).plan(scenario, job.time_budget_s)
    problems: list[str] = []
    if isinstance(result, Plan):
        problems = [str(p) for p in validate_plan(scenario, result).problems]
    return scenario, result, problems


def record(job: BenchJob, result: Plan | PlanFailure, problems: list[str],
           failure: str | None = None) -> dict[str, Any]:
    """The JSON line of one job (exactly :data:`RECORD_FIELDS`).

    ``failure`` is the failure class of a failed job (:func:`certify_failure`); an invalid
    plan is always a ``planner_failure``.
    """
    ok = isinstance(result, Plan) and not problems
    base = {"instance_file": job.instance_file, "index": job.index, "planner": job.planner}
    if isinstance(result, Plan):
        m = result.metrics
        return {**base, "success": ok, "failure_reason": None if ok else "invalid_plan",
                "failure_class": None if ok else "planner_failure",
                "planning_time_s": m.planning_time_s, "total_length_m": m.total_length_m,
                "push_length_m": m.push_length_m, "n_prerelocations": m.n_prerelocations,
                "n_blocker_removals": m.n_blocker_removals}
    return {**base, "success": False, "failure_reason": result.reason.value,
            "failure_class": failure, "planning_time_s": result.planning_time_s,
            "total_length_m": None, "push_length_m": None, "n_prerelocations": None,
            "n_blocker_removals": None}


def run_job(job: BenchJob) -> dict[str, Any]:
    """Plan, validate, certify a failure and return the record of one job.

    The certificate runs after the timed planning and is not part of its time.
    """
    scenario, result, problems = plan_job(job)
    failure = None if result.success else certify_failure(job, scenario).failure_class.value
    return record(job, result, problems, failure)


def warm_up(planner: str = "relopush") -> float:
    """Compile the numba kernels and build caches once; returns the time it took [s]."""
    t0 = time.perf_counter()
    run_job(BenchJob("m2", 0, planner, time_budget_s=30.0))
    return time.perf_counter() - t0


def _stat(values: list[float]) -> tuple[float, float]:
    return (float(np.mean(values)), float(np.std(values))) if values else (math.nan, math.nan)


def summarize(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (instance file, planner): success rate over all; means/stds over successes.

    Also ``n_infeasible`` (provably infeasible failures) and ``success_feasible_pct``, the
    success rate over the instances not provably infeasible.
    """
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["instance_file"], r["planner"]), []).append(r)
    rows = []
    for (file, planner), rs in groups.items():
        ok = [r for r in rs if r["success"]]
        infeasible = sum(r.get("failure_class") == "provably_infeasible" for r in rs)
        feasible = len(rs) - infeasible
        row: dict[str, Any] = {"instance_file": file, "planner": planner, "n": len(rs),
                               "success_pct": 100.0 * len(ok) / len(rs),
                               "n_infeasible": infeasible,
                               "success_feasible_pct": 100.0 * len(ok) / feasible
                               if feasible else math.nan}
        times = [1e3 * float(r["planning_time_s"]) for r in ok]
        row["T_p_p95_ms"] = float(np.percentile(times, 95)) if times else math.nan
        row["T_p_max_ms"] = max(times) if times else math.nan
        for key, out in (("planning_time_s", "T_p_ms"), ("total_length_m", "L_t_m"),
                         ("push_length_m", "L_p_m"), ("n_prerelocations", "N_pre"),
                         ("n_blocker_removals", "N_obs")):
            scale = 1e3 if out == "T_p_ms" else 1.0
            row[out] = tuple(v * scale for v in _stat([float(r[key]) for r in ok]))
        rows.append(row)
    return rows


def machine_info() -> dict[str, str]:
    """Platform, CPU model, core count and load average of this machine."""
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    return {"platform": platform.platform(), "python": platform.python_version(), "cpu": cpu,
            "cores": str(os.cpu_count()), "loadavg": " ".join(f"{v:.2f}" for v in load)}
