"""Execution metrics: run any policy in the env episode by episode, serially or in processes.

This is the simulated counterpart of the paper's Table III (real-robot contact losses and
execution times). :func:`run_episode` drives one episode of any policy with SB3's
``predict`` (the expert, an SB3 model, a random policy; see :mod:`agents.policies`) and
measures it with the same fields for all; :func:`episode_record` is the pure
``(spec, episode index) -> JSON record`` job; :func:`evaluate` runs many (episode k plays
instance line k when an instance file is given, and resets with seed ``seed + k`` for every
policy) and :func:`agents.summary.summarize_episodes` reduces them to the table's figures.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium as gym
import numpy as np

from agents.disturbance import Disturbance, Knocker
from agents.episode_metrics import (
    PUSH_STEPS,
    REQUIRED_FIELDS,
    EpisodeMetrics,
    EpisodeTrace,
    StepLog,
    episode_metrics,
)
from agents.expert import ExpertConfig
from agents.policies import BuildContext, Policy, parse_policy
from planners.config import PlannerConfig
from relopush_gym.envs.disturbance import NudgeConfig, NudgeWrapper

__all__ = ["PUSH_STEPS", "REQUIRED_FIELDS", "Disturbance", "EpisodeMetrics", "EpisodeTrace",
           "EvalSpec", "episode_record", "evaluate", "run_episode"]

def run_episode(env: gym.Env, policy: Policy, seed: int | None = None,
                options: dict[str, Any] | None = None, episode: int = 0,
                on_step: Callable[[gym.Env, Any], None] | None = None,
                disturbance: Disturbance | None = None, policy_name: str = "expert",
                env_id: str = "") -> EpisodeTrace:
    """Run one episode of ``policy`` in ``env`` and measure it.

    The episode ends when the env terminates (success) or truncates (time limit), or early
    when a policy with ``failed``/``finished`` flags (the expert) gives up (its plan failed)
    or has had nothing left to do for ``settle_time_s`` (its plan used up and the boxes given
    time to come to rest); those end as failures unless the env reports success.

    Args:
        env: The env (``gym.make`` result); its unwrapped env provides ``world_state``.
        policy: Anything with SB3's ``predict`` (built on this same ``env``).
        seed: Seed for ``env.reset``.
        options: Reset options, e.g. ``{"scenario": scenario}``.
        episode: Episode number stored in the metrics.
        on_step: Called after the reset and after every step (video frames, overlays).
        disturbance: Knock a pushed box off the bumper once (expert only: it needs the
            expert's push progress).
        policy_name: The spec stored in the metrics.
        env_id: The env id stored in the metrics.

    Returns:
        The metrics and the trajectory.
    """
    if disturbance is not None and not hasattr(policy, "push_progress"):
        raise ValueError(f"a disturbance needs the expert's push progress; {policy_name} has none")
    start = time.perf_counter()
    obs, info = env.reset(seed=seed, options=options)
    base: Any = env.unwrapped
    acc = StepLog()
    acc.add(base.world_state, None)
    first, solved, n_steps, think, idle = True, True, 0, 0.0, 0
    # once the plan is used up, wait this many steps for the boxes to come to rest (success)
    config = getattr(policy, "config", None)
    settle = float(getattr(config, "settle_time_s", 0.0))
    wait = math.ceil(settle / float(base.config.control_dt))
    knock = None if disturbance is None else Knocker(disturbance, 1.0 if episode % 2 else -1.0)
    while True:
        t0 = time.perf_counter()
        action, _ = policy.predict(obs, episode_start=np.array([first]), deterministic=True)
        think += time.perf_counter() - t0
        if first:
            solved, first = not getattr(policy, "failed", False), False
        if on_step is not None:
            on_step(env, policy)
        if knock is not None:
            knock(env, policy)  # type: ignore[arg-type]
        if getattr(policy, "failed", False) or idle > wait:
            break
        idle = idle + 1 if getattr(policy, "finished", False) else 0
        obs, reward, terminated, truncated, info = env.step(action)
        n_steps += 1
        acc.add(base.world_state, info, float(reward))
        if terminated or truncated:
            break
    if on_step is not None:
        on_step(env, policy)
    metrics = episode_metrics(base, policy, info, acc, n_steps, solved,
                              time.perf_counter() - start, episode, seed,
                              knock is not None and knock.done)
    metrics = replace(metrics, policy=policy_name, env_id=env_id, policy_time_s=think)
    return EpisodeTrace(metrics, np.asarray(acc.robot), np.asarray(acc.boxes))


@dataclass(frozen=True, slots=True)
class EvalSpec:
    """One evaluation job, picklable so worker processes can rebuild env and policy.

    Attributes:
        env_id: Registered env id, e.g. ``"ReloPush-m3-v0"``.
        n_episodes: Episodes to run.
        policy: Policy spec (:func:`agents.policies.parse_policy`): ``expert``, ``random``,
            ``ppo:PATH`` ...; the planner/expert settings below apply to the expert only.
        seed: Episode k is reset with seed ``seed + k``.
        instances: Instance file (episode k plays line k), or None for the env's own layouts.
        planner: Planner name for ``planners.make_planner``.
        planner_config: Planner settings (None: defaults with the expert's planner margin).
        expert: Expert settings.
        disturbance: Knock a pushed box off the bumper once per episode, or None.
        env_kwargs: Extra ``gym.make`` keyword arguments (over the policy's own, e.g. a
            model's observation mode).
        nudge: Nudge random boxes at random times (``relopush_gym.envs.disturbance``), or None.
    """

    env_id: str
    n_episodes: int
    policy: str = "expert"
    seed: int = 0
    instances: str | None = None
    planner: str = "relopush"
    planner_config: PlannerConfig | None = None
    expert: ExpertConfig = field(default_factory=ExpertConfig)
    disturbance: Disturbance | None = None
    env_kwargs: tuple[tuple[str, Any], ...] = ()
    nudge: NudgeConfig | None = None

    def __post_init__(self) -> None:
        if self.n_episodes < 1:
            raise ValueError(f"n_episodes must be >= 1, got {self.n_episodes}")


def _options(spec: EvalSpec, k: int) -> dict[str, Any] | None:
    if spec.instances is None:
        return None
    from relopush_gym.tasks.instances import load_instances

    scenarios = load_instances(spec.instances)
    if k >= len(scenarios):
        raise ValueError(f"episode {k} needs line {k} of {spec.instances}, which has "
                         f"{len(scenarios)} instances")
    return {"scenario": scenarios[k]}


def run_job(spec: EvalSpec, k: int) -> EpisodeMetrics:
    """Episode ``k`` of ``spec``: build env and policy, run, close (pure in ``(spec, k)``)."""
    loader = parse_policy(spec.policy)
    env = gym.make(spec.env_id, **(loader.env_kwargs | dict(spec.env_kwargs)))
    if spec.nudge is not None:
        env = NudgeWrapper(env, spec.nudge)
    try:
        ctx = BuildContext(seed=spec.seed + k, planner=spec.planner,
                           planner_config=spec.planner_config, expert=spec.expert)
        policy = loader.build(env, ctx)
        metrics = run_episode(env, policy, spec.seed + k, _options(spec, k), episode=k,
                              disturbance=spec.disturbance, policy_name=spec.policy,
                              env_id=spec.env_id).metrics
        if isinstance(env, NudgeWrapper):
            metrics = replace(metrics, disturbed=metrics.disturbed or bool(env.nudges),
                              n_nudges=len(env.nudges))
        return metrics
    finally:
        env.close()


def episode_record(spec: EvalSpec, k: int) -> dict[str, Any]:
    """The JSON record of episode ``k`` of ``spec`` (the job an experiment runner calls)."""
    return run_job(spec, k).to_json()


def evaluate(spec: EvalSpec, workers: int = 1) -> Iterator[EpisodeMetrics]:
    """Run the episodes of ``spec``; yields metrics in episode order as they finish.

    Args:
        spec: What to run.
        workers: Worker processes (1 runs in this process).
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    parse_policy(spec.policy)  # fail fast on a bad spec
    if spec.instances is not None:
        _options(spec, spec.n_episodes - 1)  # fail fast on a short file
    if workers == 1:
        for k in range(spec.n_episodes):
            yield run_job(spec, k)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        yield from pool.map(run_job, [spec] * spec.n_episodes, range(spec.n_episodes))
