"""Planning jobs: the runner's ``plan`` task behind ``relopush bench`` and ``relopush plan``.

One :class:`BenchJob` = one instance line x one planner. :func:`run_job` plans, validates
(an invalid plan counts as a failure), certifies a failure and returns the JSON record with
exactly :data:`RECORD_FIELDS`; ``agents.runner.summary`` reduces records to the paper's
Tables I and II.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from planners import make_planner
from planners.certificate import Certificate, Certifier
from planners.config import PlannerConfig
from planners.plan import Plan, PlanFailure
from planners.validate import validate_plan
from relopush_gym.tasks.instances import load_scenarios
from relopush_gym.tasks.scenario import Scenario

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
