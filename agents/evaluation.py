"""Execution metrics: run a policy in the env episode by episode, serially or in processes.

This is the simulated counterpart of the paper's Table III (real-robot contact losses and
execution times). :func:`run_episode` drives one episode and measures it; :func:`evaluate`
runs many (episode k plays instance line k when an instance file is given) and
:func:`agents.summary.summarize` reduces them to the table's figures.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from agents.disturbance import Disturbance, Knocker
from agents.expert import ExpertConfig, ReloPushExpert, execution_planner
from agents.expert.config import for_actuation
from planners.config import PlannerConfig
from relopush_gym.state_source import EnvStateSource

__all__ = ["REQUIRED_FIELDS", "Disturbance", "EpisodeMetrics", "EpisodeTrace", "EvalSpec",
           "evaluate", "run_episode"]

#: The per-episode JSON fields the issue fixes (Table III plus planning); more follow them.
REQUIRED_FIELDS = ("success", "execution_time_s", "n_contact_losses", "n_replans",
                   "driven_length_m", "max_box_error_m", "planning_time_s")


@dataclass(frozen=True, slots=True)
class EpisodeMetrics:
    """What one executed episode measured.

    Attributes:
        success: Every box at its goal within the env's tolerances (the env's is_success).
        execution_time_s: Simulated time from reset to the end of the episode [s].
        n_contact_losses: Times a box left the bumper during a push.
        n_replans: Plan calls after the first.
        driven_length_m: Path length driven by the rear axle [m].
        max_box_error_m: Largest distance of a pushed box from its planned pose [m].
        planning_time_s: Wall-clock time of all plan calls [s].
        planner_solved: Whether the first plan call succeeded.
        n_steps: Env steps taken.
        wall_contact_steps: Steps during which the car touched a wall.
        final_position_errors_m: Per-box distance to its goal at the end [m].
        final_yaw_errors_rad: Per-box yaw error at the end, modulo 90 degrees [rad].
        wall_time_s: Wall-clock time of the episode, planning included [s].
        episode: Episode number within the evaluation.
        seed: Seed given to ``env.reset``.
        replan_reasons: Why each re-plan happened.
        disturbed: Whether a :class:`Disturbance` was applied.
    """

    success: bool
    execution_time_s: float
    n_contact_losses: int
    n_replans: int
    driven_length_m: float
    max_box_error_m: float
    planning_time_s: float
    planner_solved: bool
    n_steps: int
    wall_contact_steps: int
    final_position_errors_m: tuple[float, ...]
    final_yaw_errors_rad: tuple[float, ...]
    wall_time_s: float
    episode: int = 0
    seed: int | None = None
    replan_reasons: tuple[str, ...] = ()
    disturbed: bool = False

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict; the issue's fields come first."""
        d = asdict(self)
        return {k: d[k] for k in REQUIRED_FIELDS} | {
            k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()
            if k not in REQUIRED_FIELDS}


@dataclass(frozen=True, slots=True)
class EpisodeTrace:
    """The metrics of an episode and what it looked like (for plots and videos).

    Attributes:
        metrics: The episode's measurements.
        robot_path: ``(T + 1, 3)`` rear-axle poses, one per step and the reset pose.
        box_paths: ``(T + 1, N, 3)`` box poses.
    """

    metrics: EpisodeMetrics
    robot_path: NDArray[np.float64]
    box_paths: NDArray[np.float64]


@dataclass(slots=True)
class _Accumulator:
    robot: list[np.ndarray] = field(default_factory=list)
    boxes: list[np.ndarray] = field(default_factory=list)
    wall_steps: int = 0

    def add(self, world: Any, info: dict[str, Any] | None) -> None:
        self.robot.append(np.array(world.robot))
        self.boxes.append(np.array(world.boxes))
        if info is not None:
            self.wall_steps += int(bool(info.get("car_wall_contact", False)))

    def driven_length(self) -> float:
        r = np.asarray(self.robot)
        return float(np.hypot(*np.diff(r[:, :2], axis=0).T).sum()) if len(r) > 1 else 0.0


def run_episode(env: gym.Env, policy: ReloPushExpert, seed: int | None = None,
                options: dict[str, Any] | None = None, episode: int = 0,
                on_step: Callable[[gym.Env, ReloPushExpert], None] | None = None,
                disturbance: Disturbance | None = None) -> EpisodeTrace:
    """Run one episode of ``policy`` in ``env`` and measure it.

    The episode ends when the env terminates (success) or truncates (time limit), or early
    when the expert gives up (its plan failed) or has had nothing left to do for
    ``settle_time_s`` (the plan used up and the boxes given time to come to rest); those end
    as failures unless the env reports success.

    Args:
        env: The env (``gym.make`` result); its unwrapped env provides ``world_state``.
        policy: The expert, built on this same ``env``.
        seed: Seed for ``env.reset``.
        options: Reset options, e.g. ``{"scenario": scenario}``.
        episode: Episode number stored in the metrics.
        on_step: Called after the reset and after every step (video frames, overlays).
        disturbance: Knock a pushed box off the bumper once (see :class:`Disturbance`).

    Returns:
        The metrics and the trajectory.
    """
    start = time.perf_counter()
    obs, info = env.reset(seed=seed, options=options)
    base: Any = env.unwrapped
    acc = _Accumulator()
    acc.add(base.world_state, None)
    first, solved, n_steps, idle = True, False, 0, 0
    # once the plan is used up, wait this many steps for the boxes to come to rest (success)
    wait = math.ceil(policy.config.settle_time_s / float(base.config.control_dt))
    knock = None if disturbance is None else Knocker(disturbance, 1.0 if episode % 2 else -1.0)
    while True:
        action, _ = policy.predict(obs, episode_start=np.array([first]))
        if first:
            solved, first = not policy.failed, False
        if on_step is not None:
            on_step(env, policy)
        if knock is not None:
            knock(env, policy)
        if policy.failed or idle > wait:
            break
        idle = idle + 1 if policy.finished else 0
        obs, _, terminated, truncated, info = env.step(action)
        n_steps += 1
        acc.add(base.world_state, info)
        if terminated or truncated:
            break
    if on_step is not None:
        on_step(env, policy)
    metrics = _metrics(base, policy, info, acc, n_steps, solved, time.perf_counter() - start,
                       episode, seed, knock is not None and knock.done)
    return EpisodeTrace(metrics, np.asarray(acc.robot), np.asarray(acc.boxes))


def _metrics(base: Any, policy: ReloPushExpert, info: dict[str, Any], acc: _Accumulator,
             n_steps: int, solved: bool, wall: float, episode: int,
             seed: int | None, disturbed: bool) -> EpisodeMetrics:
    stats = policy.stats
    pos = np.asarray(info.get("box_position_errors", []), dtype=np.float64)
    yaw = np.asarray(info.get("box_yaw_errors", []), dtype=np.float64)
    return EpisodeMetrics(
        success=bool(info.get("is_success", False)),
        execution_time_s=float(base.world_state.t),
        n_contact_losses=stats.n_contact_losses,
        n_replans=stats.n_replans,
        driven_length_m=acc.driven_length(),
        max_box_error_m=float(stats.max_box_error_m),
        planning_time_s=float(stats.planning_time_s),
        planner_solved=solved,
        n_steps=n_steps,
        wall_contact_steps=acc.wall_steps,
        final_position_errors_m=tuple(float(v) for v in pos),
        final_yaw_errors_rad=tuple(float(v) for v in yaw),
        wall_time_s=float(wall),
        episode=episode,
        seed=seed,
        replan_reasons=tuple(stats.replan_reasons),
        disturbed=disturbed,
    )


@dataclass(frozen=True, slots=True)
class EvalSpec:
    """One evaluation job, picklable so worker processes can rebuild env and expert.

    Attributes:
        env_id: Registered env id, e.g. ``"ReloPush-m3-v0"``.
        n_episodes: Episodes to run.
        seed: Episode k is reset with seed ``seed + k``.
        instances: Instance file (episode k plays line k), or None for the env's own layouts.
        planner: Planner name for ``planners.make_planner``.
        planner_config: Planner settings (None: defaults with the expert's planner margin).
        expert: Expert settings.
        disturbance: Knock a pushed box off the bumper once per episode, or None.
        env_kwargs: Extra ``gym.make`` keyword arguments.
    """

    env_id: str
    n_episodes: int
    seed: int = 0
    instances: str | None = None
    planner: str = "relopush"
    planner_config: PlannerConfig | None = None
    expert: ExpertConfig = field(default_factory=ExpertConfig)
    disturbance: Disturbance | None = None
    env_kwargs: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.n_episodes < 1:
            raise ValueError(f"n_episodes must be >= 1, got {self.n_episodes}")


def _options(spec: EvalSpec, k: int) -> dict[str, Any] | None:
    if spec.instances is None:
        return None
    from relopush_gym.instances import load_instances

    scenarios = load_instances(spec.instances)
    if k >= len(scenarios):
        raise ValueError(f"episode {k} needs line {k} of {spec.instances}, which has "
                         f"{len(scenarios)} instances")
    return {"scenario": scenarios[k]}


def expert_for_env(config: ExpertConfig, env: gym.Env) -> ExpertConfig:
    """``config`` told the env's actuation model (command latency, motor deadband).

    Under the ``real_robot`` randomization the car applies commands a step late and cannot
    hold speeds inside the VESC's deadband; the expert is told both, as it would be after
    measuring them on the real car (docs/hardware.md).
    """
    rand = env.unwrapped.config.randomization_settings  # type: ignore[attr-defined]
    band = rand.speed_deadband
    if not rand.action_latency and band is None:
        return config
    return for_actuation(config, rand.action_latency, band[2] if band is not None else 0.0)


def _run_job(spec: EvalSpec, k: int) -> EpisodeMetrics:
    from planners import make_planner

    env = gym.make(spec.env_id, **dict(spec.env_kwargs))
    try:
        tolerance = EnvStateSource(env).goal_tolerance
        planner = (execution_planner(spec.planner, spec.expert, tolerance)
                   if spec.planner_config is None
                   else make_planner(spec.planner, spec.planner_config.with_(
                       goal_tolerance=tolerance.position, yaw_tolerance=tolerance.yaw)))
        expert = ReloPushExpert(env, planner, expert_for_env(spec.expert, env))
        return run_episode(env, expert, spec.seed + k, _options(spec, k), episode=k,
                           disturbance=spec.disturbance).metrics
    finally:
        env.close()


def evaluate(spec: EvalSpec, workers: int = 1) -> Iterator[EpisodeMetrics]:
    """Run the episodes of ``spec``; yields metrics in episode order as they finish.

    Args:
        spec: What to run.
        workers: Worker processes (1 runs in this process).
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if spec.instances is not None:
        _options(spec, spec.n_episodes - 1)  # fail fast on a short file
    if workers == 1:
        for k in range(spec.n_episodes):
            yield _run_job(spec, k)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        yield from pool.map(_run_job, [spec] * spec.n_episodes, range(spec.n_episodes))
