"""Execution metrics: run any policy in the env episode by episode, serially or in processes.

This is the simulated counterpart of the paper's Table III (real-robot contact losses and
execution times). :func:`run_episode` drives one episode of any policy with SB3's
``predict`` (the expert, an SB3 model, a random policy; see :mod:`agents.policies`) and
measures it with the same fields for all; :func:`episode_record` is the pure
``(spec, episode index) -> JSON record`` job; :func:`evaluate` runs many (episode k plays
instance line k when an instance file is given, and resets with seed ``seed + k`` for every
policy) and :func:`agents.summary.summarize` reduces them to the table's figures.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from agents.disturbance import Disturbance, Knocker
from agents.expert import ExpertConfig
from agents.policies import BuildContext, Policy, parse_policy
from planners.config import PlannerConfig

__all__ = ["PUSH_STEPS", "REQUIRED_FIELDS", "Disturbance", "EpisodeMetrics", "EpisodeTrace",
           "EvalSpec", "episode_record", "evaluate", "run_episode"]

#: A box counts as pushed after this many consecutive steps on the bumper (0.5 s at 10 Hz);
#: leaving the bumper afterwards away from its goal is a contact release.
PUSH_STEPS = 5

#: The per-episode JSON fields the issue fixes (Table III plus planning); more follow them.
REQUIRED_FIELDS = ("success", "execution_time_s", "n_contact_losses", "n_replans",
                   "driven_length_m", "max_box_error_m", "planning_time_s")


@dataclass(frozen=True, slots=True)
class EpisodeMetrics:
    """What one executed episode measured.

    Attributes:
        success: Every box at its goal within the env's tolerances (the env's is_success).
        execution_time_s: Simulated time from reset to the end of the episode [s].
        n_contact_losses: Times a box left the bumper during a push: the expert's own count
            (against its plan); for other policies the harness's ``n_contact_releases``.
        n_replans: Plan calls after the first (0 for policies without a planner).
        driven_length_m: Path length driven by the rear axle [m].
        max_box_error_m: Largest distance of a pushed box from its planned pose [m] (NaN,
            JSON null, for policies without a plan).
        planning_time_s: Wall-clock time of all plan calls [s] (0 without a planner).
        planner_solved: Whether the first plan call succeeded (True without a planner).
        n_steps: Env steps taken.
        wall_contact_steps: Steps during which the car touched a wall.
        final_position_errors_m: Per-box distance to its goal at the end [m].
        final_yaw_errors_rad: Per-box yaw error at the end, modulo 90 degrees [rad].
        wall_time_s: Wall-clock time of the episode, planning included [s].
        episode: Episode number within the evaluation.
        seed: Seed given to ``env.reset``.
        replan_reasons: Why each re-plan happened.
        disturbed: Whether a :class:`Disturbance` was applied.
        policy: The policy spec (``expert``, ``ppo:PATH`` ...).
        env_id: The env id (empty if unknown).
        episode_return: Sum of the env's rewards.
        n_contact_releases: Harness-measured, same for every policy: a box that had been on
            the bumper for :data:`PUSH_STEPS` steps left it while not at its goal.
        policy_time_s: Wall-clock time spent in ``predict`` [s] (planning included).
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
    policy: str = "expert"
    env_id: str = ""
    episode_return: float = 0.0
    n_contact_releases: int = 0
    policy_time_s: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (NaN -> null); the issue's fields come first."""
        d = {k: _jsonable(v) for k, v in asdict(self).items()}
        return {k: d[k] for k in REQUIRED_FIELDS} | {
            k: v for k, v in d.items() if k not in REQUIRED_FIELDS}


def _jsonable(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, float) and math.isnan(v):
        return None
    return v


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
    ret: float = 0.0
    releases: int = 0
    on_bumper: np.ndarray | None = None  # consecutive steps each box has been on the bumper

    def add(self, world: Any, info: dict[str, Any] | None, reward: float = 0.0) -> None:
        self.robot.append(np.array(world.robot))
        self.boxes.append(np.array(world.boxes))
        if info is not None:
            self.wall_steps += int(bool(info.get("car_wall_contact", False)))
            self.ret += float(reward)
            self._contacts(info)

    def _contacts(self, info: dict[str, Any]) -> None:
        touch = np.asarray(info.get("bumper_contacts", ()), dtype=bool)
        # a box let go within tolerance is delivered, not lost (whether or not it has settled)
        at_goal = np.asarray(info.get("boxes_in_tolerance", info.get(
            "boxes_at_goal", np.zeros_like(touch))), dtype=bool)
        if self.on_bumper is None or self.on_bumper.shape != touch.shape:
            self.on_bumper = np.zeros(touch.shape, dtype=np.int64)
        released = (~touch) & (self.on_bumper >= PUSH_STEPS) & ~at_goal
        self.releases += int(released.sum())
        self.on_bumper = np.where(touch, self.on_bumper + 1, 0)

    def driven_length(self) -> float:
        r = np.asarray(self.robot)
        return float(np.hypot(*np.diff(r[:, :2], axis=0).T).sum()) if len(r) > 1 else 0.0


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
    acc = _Accumulator()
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
    metrics = _metrics(base, policy, info, acc, n_steps, solved, time.perf_counter() - start,
                       episode, seed, knock is not None and knock.done)
    metrics = replace(metrics, policy=policy_name, env_id=env_id, episode_return=acc.ret,
                      n_contact_releases=acc.releases, policy_time_s=think)
    return EpisodeTrace(metrics, np.asarray(acc.robot), np.asarray(acc.boxes))


def _metrics(base: Any, policy: Any, info: dict[str, Any], acc: _Accumulator,
             n_steps: int, solved: bool, wall: float, episode: int,
             seed: int | None, disturbed: bool) -> EpisodeMetrics:
    stats = getattr(policy, "stats", None)
    pos = np.asarray(info.get("box_position_errors", []), dtype=np.float64)
    yaw = np.asarray(info.get("box_yaw_errors", []), dtype=np.float64)
    return EpisodeMetrics(
        success=bool(info.get("is_success", False)),
        execution_time_s=float(base.world_state.t),
        n_contact_losses=acc.releases if stats is None else stats.n_contact_losses,
        n_replans=0 if stats is None else stats.n_replans,
        driven_length_m=acc.driven_length(),
        max_box_error_m=math.nan if stats is None else float(stats.max_box_error_m),
        planning_time_s=0.0 if stats is None else float(stats.planning_time_s),
        planner_solved=solved,
        n_steps=n_steps,
        wall_contact_steps=acc.wall_steps,
        final_position_errors_m=tuple(float(v) for v in pos),
        final_yaw_errors_rad=tuple(float(v) for v in yaw),
        wall_time_s=float(wall),
        episode=episode,
        seed=seed,
        replan_reasons=() if stats is None else tuple(stats.replan_reasons),
        disturbed=disturbed,
    )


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


def run_job(spec: EvalSpec, k: int) -> EpisodeMetrics:
    """Episode ``k`` of ``spec``: build env and policy, run, close (pure in ``(spec, k)``)."""
    loader = parse_policy(spec.policy)
    env = gym.make(spec.env_id, **(loader.env_kwargs | dict(spec.env_kwargs)))
    try:
        ctx = BuildContext(seed=spec.seed + k, planner=spec.planner,
                           planner_config=spec.planner_config, expert=spec.expert)
        policy = loader.build(env, ctx)
        return run_episode(env, policy, spec.seed + k, _options(spec, k), episode=k,
                           disturbance=spec.disturbance, policy_name=spec.policy,
                           env_id=spec.env_id).metrics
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
