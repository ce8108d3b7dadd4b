"""Table III style reduction of many executed episodes, and reading results back."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agents.evaluation import EpisodeMetrics


@dataclass(frozen=True, slots=True)
class EvalSummary:
    """Table III style figures of many episodes (means and population standard deviations).

    Attributes:
        n_episodes: Episodes run.
        n_planner_solved: Episodes whose first plan succeeded.
        n_success: Episodes that ended with every box at its goal.
        contact_losses: (mean, std) contact losses per episode, over planner-solved episodes.
        execution_time_s: (mean, std) execution time of successful episodes [s].
        replans: (mean, std) re-plans per planner-solved episode.
        driven_length_m: (mean, std) driven length of successful episodes [m].
        planning_time_s: (mean, std) planning time per episode [s].
        wall_time_s: Total wall-clock time of the episodes [s].
        sim_time_s: Total simulated time of the episodes [s].
        final_position_m: (median, 90th percentile, max) final position error [m] over every
            box of every planner-solved episode (failed ones included).
        final_yaw_deg: The same for the final yaw error modulo 90 degrees [deg].
    """

    n_episodes: int
    n_planner_solved: int
    n_success: int
    contact_losses: tuple[float, float]
    execution_time_s: tuple[float, float]
    replans: tuple[float, float]
    driven_length_m: tuple[float, float]
    planning_time_s: tuple[float, float]
    wall_time_s: float
    sim_time_s: float
    final_position_m: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    final_yaw_deg: tuple[float, float, float] = (math.nan, math.nan, math.nan)

    @property
    def execution_success(self) -> float:
        """Successes as a fraction of the planner-solved episodes (nan if none)."""
        return self.n_success / self.n_planner_solved if self.n_planner_solved else math.nan


def _mean_std(values: list[float]) -> tuple[float, float]:
    if not values:
        return (math.nan, math.nan)
    a = np.asarray(values, dtype=np.float64)
    return (float(a.mean()), float(a.std()))


def _spread(values: list[float]) -> tuple[float, float, float]:
    """(median, 90th percentile, max) of ``values``; NaNs when empty."""
    if not values:
        return (math.nan, math.nan, math.nan)
    a = np.asarray(values, dtype=np.float64)
    return (float(np.median(a)), float(np.percentile(a, 90)), float(a.max()))


def summarize_episodes(metrics: list[EpisodeMetrics]) -> EvalSummary:
    """Reduce episodes to the Table III figures (see :class:`EvalSummary`)."""
    solved = [m for m in metrics if m.planner_solved]
    ok = [m for m in metrics if m.success]
    return EvalSummary(
        n_episodes=len(metrics),
        n_planner_solved=len(solved),
        n_success=len(ok),
        contact_losses=_mean_std([m.n_contact_losses for m in solved]),
        execution_time_s=_mean_std([m.execution_time_s for m in ok]),
        replans=_mean_std([m.n_replans for m in solved]),
        driven_length_m=_mean_std([m.driven_length_m for m in ok]),
        planning_time_s=_mean_std([m.planning_time_s for m in metrics]),
        wall_time_s=float(sum(m.wall_time_s for m in metrics)),
        sim_time_s=float(sum(m.execution_time_s for m in metrics)),
        final_position_m=_spread([e for m in solved for e in m.final_position_errors_m]),
        final_yaw_deg=_spread([math.degrees(e) for m in solved for e in m.final_yaw_errors_rad]),
    )
