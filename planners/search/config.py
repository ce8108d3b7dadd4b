"""Hybrid A* settings and outcomes: :class:`HybridAStarConfig` and :class:`SearchStatus`.

Kept apart from the search itself so the lattice and heuristic helpers (``support``) and the
planner's config can name them without importing the search (no import cycle, no numba).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum


@dataclass(frozen=True, slots=True)
class HybridAStarConfig:
    """Search parameters; lengths in metres, angles in radians, times in seconds.

    Attributes:
        turning_radius: Minimum turning radius of the primitives and the analytic shot
            (free driving 0.29 / tan(0.28) = 1.0085 m; pushing 1.5496 m).
        step: Arc length of one primitive (the original's r * delta = 0.2567 m).
        n_steer: Number of curvatures per direction, evenly spread over +-1/turning_radius
            (odd, so straight driving is one of them).
        xy_resolution: Cell size of the closed set.
        yaw_bins: Heading cells of the closed set.
        allow_reverse: Generate reverse primitives and use Reeds-Shepp shots.
        reverse_penalty: Cost multiplier on reverse arc length (>= 1 keeps h admissible).
        direction_switch_penalty: Cost added per change between forward and reverse [m].
        steer_change_penalty: Cost added per change of curvature between primitives [m].
        analytic_every: Try the analytic shot every this many expansions (and at the start).
        analytic_near: Always try the shot when the node is closer than this to the goal.
        shot_candidates: Analytic curves tried per shot, shortest first (all RS words / the
            six Dubins words; 1 = only the shortest, as in the original).
        shot_length_ratio: Alternatives longer than this times the shortest are not tried
            (trades a little planning time for shorter paths).
        goal_approach: Distances [m] behind and ahead of the goal along its heading of extra
            shot targets, used when reversing is allowed: a shot may end there and finish
            with a checked straight run (forward or backing in) into the goal. Helps tight
            goals (a box ahead, a wall behind); forward-only searches do not use them (it
            only cost time there).
        escape_targets: Open poses a few short moves from the goal that are added as shot
            targets when the goal sits in a pocket (:mod:`planners.search.escape`); 0 turns
            them off. Reversing only.
        escape_after: Expansions before the escape targets are added: a query that ends
            sooner plans as without them, one stuck in a pocket is spared its cap. A goal
            that no primitive leaves (``escape.in_pocket``) gets them at once.
        escape_step: Arc length [m] of the escape search's primitives (shorter than
            ``step``, to fit pockets that a full primitive overshoots).
        max_expansions: Expansion budget; exceeding it gives BUDGET_EXCEEDED.
        time_budget_s: Wall-clock budget of one query.
        check_step: Maximum spacing of footprint checks along primitives and shots.
        heuristic_resolution: Cell size of the holonomic (grid) heuristic.
    """

    turning_radius: float = 0.29 / math.tan(0.28)
    step: float = 0.2566667
    n_steer: int = 5
    xy_resolution: float = 0.1
    yaw_bins: int = 72
    allow_reverse: bool = True
    reverse_penalty: float = 1.5
    direction_switch_penalty: float = 0.5
    steer_change_penalty: float = 0.05
    analytic_every: int = 5
    analytic_near: float = 0.8
    shot_candidates: int = 4
    shot_length_ratio: float = 1.2
    goal_approach: tuple[float, ...] = (0.1, 0.2)
    escape_targets: int = 6
    escape_after: int = 256
    escape_step: float = 0.1
    max_expansions: int = 20000
    time_budget_s: float = 1.0
    check_step: float = 0.05
    heuristic_resolution: float = 0.1

    def __post_init__(self) -> None:
        for name in ("turning_radius", "step", "xy_resolution", "time_budget_s", "check_step",
                     "heuristic_resolution", "escape_step"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"HybridAStarConfig.{name} must be finite and > 0, got {v!r}")
        if self.n_steer < 1 or self.n_steer % 2 == 0:
            raise ValueError(f"HybridAStarConfig.n_steer must be odd and >= 1, got {self.n_steer}")
        if (self.yaw_bins < 4 or self.max_expansions < 1 or self.analytic_every < 1
                or self.shot_candidates < 1 or self.escape_targets < 0
                or self.escape_after < 0):
            raise ValueError("HybridAStarConfig: yaw_bins >= 4, max_expansions >= 1, "
                             "analytic_every >= 1, shot_candidates >= 1, escape_targets >= 0 "
                             "and escape_after >= 0 are required")
        if not all(math.isfinite(d) and d > 0.0 for d in self.goal_approach):
            raise ValueError("HybridAStarConfig.goal_approach distances must be finite and > 0")
        if not self.shot_length_ratio >= 1.0:
            raise ValueError("HybridAStarConfig.shot_length_ratio must be >= 1")
        if self.reverse_penalty < 1.0 or self.direction_switch_penalty < 0.0 \
                or self.steer_change_penalty < 0.0:
            raise ValueError("HybridAStarConfig: reverse_penalty >= 1 and penalties >= 0 "
                             "keep the heuristic admissible")


class SearchStatus(Enum):
    """How a Hybrid A* query ended."""

    FOUND = "found"
    NO_PATH = "no_path"
    BUDGET_EXCEEDED = "budget_exceeded"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"
