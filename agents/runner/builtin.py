"""The built-in task kinds: ``plan`` (bench), ``episode`` (eval) and ``echo`` (smoke tests).

``plan`` wraps :func:`agents.runner.plan_jobs.plan_job`; ``episode`` wraps the evaluation's
per-episode function ``agents.evaluation.run_job(spec, k)``, so ``relopush eval`` and the
runner measure exactly the same thing.
"""

from __future__ import annotations

import time
from dataclasses import asdict
from typing import TYPE_CHECKING, Any

from agents.runner.jobs import InstanceRef, Job, jsonable

if TYPE_CHECKING:
    from agents.evaluation import EpisodeMetrics, EvalSpec


def plan_warm_up() -> None:
    """Compile the numba kernels once per worker (untimed; not in any planning time)."""
    from agents.runner.plan_jobs import warm_up

    warm_up()


def plan_jobs(instances: list[InstanceRef], planners: list[str], limit: int | None,
              workspace: tuple[float, float], time_budget_s: float,
              paper_mode: bool) -> list[Job]:
    """One ``plan`` job per planner x instance line (the first ``limit`` lines of each file)."""
    jobs = []
    for inst in instances:
        n = inst.n_lines if limit is None else min(inst.n_lines, limit)
        for planner in planners:
            settings = {"planner": planner, "workspace": list(workspace),
                        "time_budget_s": time_budget_s, "paper_mode": paper_mode}
            jobs += [Job("plan", settings, k, None, inst) for k in range(n)]
    return jobs


def plan_task(job: Job) -> dict[str, Any]:
    """Plan one instance line, validate the plan, certify a failure, return the record."""
    from agents.runner.plan_jobs import BenchJob, certify_failure, plan_job, record
    from planners.plan import Plan

    if job.instance is None:
        raise ValueError("a plan job needs an instance file")
    s = job.settings
    bench = BenchJob(job.instance.path, job.index, s["planner"], tuple(s["workspace"]),
                     float(s["time_budget_s"]), bool(s["paper_mode"]))
    scenario, result, problems = plan_job(bench)
    # the certificate runs after the timed planning and is not part of its time
    failure = None if result.success else certify_failure(bench, scenario).failure_class.value
    rec = record(bench, result, problems, failure)
    rec["instance_file"] = job.instance.name
    rec["plan_valid"] = isinstance(result, Plan) and not problems
    rec["validation_problems"] = list(problems)
    return rec


def episode_jobs(spec: EvalSpec, instances: InstanceRef | None) -> list[Job]:
    """One ``episode`` job per episode of ``spec`` (episode k: seed ``spec.seed + k``)."""
    settings = jsonable(asdict(spec))
    settings.pop("n_episodes", None)
    settings.pop("instances", None)
    if settings.get("nudge", 0) is None:  # keeps the keys of runs without nudges
        settings.pop("nudge")
    return [Job("episode", settings, k, spec.seed + k, instances, payload=spec)
            for k in range(spec.n_episodes)]


def episode_task(job: Job) -> dict[str, Any]:
    """Run episode ``job.index`` of the job's ``EvalSpec`` and return its record."""
    from agents.evaluation import EvalSpec, run_job

    spec: EvalSpec = job.payload
    if not isinstance(spec, EvalSpec):
        raise ValueError("an episode job carries its EvalSpec as payload")
    metrics = run_job(spec, job.index)
    policy = getattr(spec, "policy", None) or "expert"
    return {**metrics.to_json(), "failure_reason": episode_failure(spec, metrics),
            "env_id": spec.env_id, "policy": str(policy), "planner": spec.planner}


def episode_failure(spec: EvalSpec, m: EpisodeMetrics) -> str | None:
    """Why an episode failed, from what its metrics show (None on success).

    ``planner_failed``: the first plan call failed; ``time_limit``: the env truncated;
    ``replans_exhausted``: the expert used every re-plan; ``not_at_goal``: the expert ended
    (plan done or given up after a failed re-plan) with a box off its goal.
    """
    import gymnasium as gym

    if m.success:
        return None
    if not m.planner_solved:
        return "planner_failed"
    limit = dict(spec.env_kwargs).get("max_episode_steps", gym.spec(spec.env_id)
                                      .max_episode_steps)
    if limit is not None and m.n_steps >= int(limit):
        return "time_limit"
    if m.n_replans >= spec.expert.max_replans:
        return "replans_exhausted"
    return "not_at_goal"


def echo_task(job: Job) -> dict[str, Any]:
    """Smoke-test task: sleeps ``sleep_s``, fails when ``fail`` is set, echoes its value."""
    time.sleep(float(job.settings.get("sleep_s", 0.0)))
    if job.settings.get("raise"):
        raise RuntimeError(f"asked to raise on job {job.index}")
    ok = not job.settings.get("fail", False)
    return {"success": ok, "failure_reason": None if ok else "asked_to_fail",
            "value": job.index * 2, "seed_seen": job.seed}
