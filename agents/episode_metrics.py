"""What an executed episode measured, the same fields for every policy.

:class:`EpisodeMetrics` is one episode's record (``to_json``: the paper's Table III fields
first); :class:`EpisodeTrace` adds its robot and box paths; :class:`StepLog` accumulates
them step by step, including the harness's own contact-release count that every policy
shares. :func:`agents.evaluation.run_episode` fills them in.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: A box counts as pushed after this many consecutive steps on the bumper (0.5 s at 10 Hz);
#: leaving the bumper afterwards away from its goal is a contact release.
PUSH_STEPS = 5

#: The fixed per-episode JSON fields (Table III plus planning); more follow them.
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
        n_nudges: Boxes nudged by ``relopush_gym.envs.disturbance.NudgeWrapper`` this episode.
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
    n_nudges: int = 0

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (NaN -> null); the fixed fields come first."""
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
class StepLog:
    """Per-step record of an episode: poses, wall contact, return, contact releases."""

    robot: list[np.ndarray] = field(default_factory=list)
    boxes: list[np.ndarray] = field(default_factory=list)
    wall_steps: int = 0
    ret: float = 0.0
    releases: int = 0
    on_bumper: np.ndarray | None = None  # consecutive steps each box has been on the bumper

    def add(self, world: Any, info: dict[str, Any] | None, reward: float = 0.0) -> None:
        """Record one step's world (and its ``info`` and ``reward``; None at reset)."""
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
        """Path length of the rear axle so far [m]."""
        r = np.asarray(self.robot)
        return float(np.hypot(*np.diff(r[:, :2], axis=0).T).sum()) if len(r) > 1 else 0.0


def episode_metrics(base: Any, policy: Any, info: dict[str, Any], acc: StepLog,
                    n_steps: int, solved: bool, wall: float, episode: int,
                    seed: int | None, disturbed: bool) -> EpisodeMetrics:
    """The record of an episode that ended with ``info`` (expert stats where present)."""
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
        episode_return=acc.ret,
        n_contact_releases=acc.releases,
    )
