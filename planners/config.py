"""Typed configuration of the push planners (ReloPush, NPR, MP).

Defaults are the reference values of ``relopush_reference.md`` (sections 2, 5-9) except where
``docs/planner.md`` lists a deliberate deviation. ``paper_mode=True`` switches off every
improvement beyond the paper so the benchmark can report both behaviours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from relopush_gym.envs.state_source import DEFAULT_TOLERANCE
from relopush_gym.validation import require_finite

if TYPE_CHECKING:  # hybrid_astar imports numba kernels; keep this module cheap to import
    from planners.search.config import HybridAStarConfig


@dataclass(frozen=True, slots=True)
class PlannerConfig:
    """Parameters shared by all planners.

    Attributes:
        r_push: Minimum turning radius of the rear axle while pushing [m]
            (0.29 / tan 0.185: the push-stable steering limit).
        r_free: Minimum turning radius when not pushing [m] (0.29 / tan 0.28).
        standoff: Gap between bumper and box face at the approach goal [m]; the car then drives
            this far straight in to contact (counted as driven length).
        retreat: How far the car backs out along its own push path after a push [m], so the
            next Hybrid A* query starts clear of the box it just released.
        sample_step: Spacing of path samples and collision checks [m].
        wall_margin: The footprint must stay this far inside the walls [m].
        obstacle_margin: Inflation of every obstacle square [m].
        sweep_tolerance: Every motion is checked continuously between its samples, not only
            at them (conservative advancement, ``docs/planner_geometry.md``); the footprint
            may penetrate a box or a wall by at most this much [m] anywhere between checked
            poses. 0 checks the samples only (the paper's behaviour).
        prerelocation: Repair invalid Short push edges by relocating the pushed box (ReloPush).
        prereloc_step: Candidate spacing along each push direction [m] (reference: 0.1).
        extended_prereloc: When a round's paper-style graph leads to no delivery, rebuild it
            repairing every invalid edge with any free candidate (an improvement; the paper
            repairs only Short edges, with candidates that give Long paths).
        max_prereloc_tries: Nearest candidates examined per invalid edge (0 = no limit).
        blocker_removal: Relocate boxes sitting on intermediate graph vertices.
        through_penalty: In the extended (dead-end) graph, an invalid edge that one more box
            blocks becomes an edge with that box as a blocker, weighted length + this [m].
        blocker_step: Step of the blocker relocation search [m].
        blocker_spread: A second target per direction lies at least this much [m] beyond the
            first (an improvement; paper mode keeps one per direction).
        blocker_clearance: Required clearance [m] of a blocker's new centre from other boxes
            and from the delivery corridor (reference 0.62 = 2*0.075 + 0.3 + 0.12 + 0.05).
        retry_orders: On a dead end, retry with another first delivery (an improvement).
        deep_backtracks: With ``retry_orders``, when every attempt has dead-ended, the
            attempts run once more with this many times the backtracking allowance (a
            bounded depth-first search over delivery orders; 1 = no such pass).
        max_parks: With ``retry_orders``, a round whose deliveries all fail may push one
            remaining box straight out of the way and go on, at most this many times per
            attempt (an improvement; 0 = never).
        park_targets: Straight targets offered per box when parking, nearest first.
        push_search: With ``retry_orders``, once the plain search has failed, a box the
            round's graph cannot deliver gets forward Hybrid A* pushes to its goal's arrivals
            (an improvement, ``planners.relopush.last_resort``).
        push_search_expansions: Expansion cap of one such push search (deterministic).
        push_search_time_s: Wall-clock safety cap of one push search [s], set well above the
            expansion cap's cost so that results do not depend on machine load.
        merged_rounds: With ``retry_orders``, once every pass above has failed, a pass
            (with parking) offers each round's paper-graph entries, extended-graph entries
            and single-edge deliveries (side -> own arrival, even where a cheaper path via
            other boxes exists) in one order, priority boxes first, cheapest first. Before,
            a box whose entries are all in the extended graph, or whose cheapest path needs
            a blocker that cannot be placed, was tried only after every other box's paper
            entries (an improvement beyond the paper).
        relocation_search: With ``retry_orders``, two passes where every remaining box
            gets face-changing pushes from the box-pose search (``planners.push_reach.search``,
            ``last_resort``) after a round's other options, the stuck boxes' first in each
            round after a restart: one with parking right after the plain pass (in place
            of the pass with parking alone, which it contains), and (with
            ``push_search``) a last one after the merged rounds that also has the searched
            pushes (an improvement beyond the paper).
        relocation_cells: Cell cap of one such search (deterministic). The search expands
            the reached poses nearest the goal first, ``PushReachConfig.batch`` at a time.
        relocation_shots: Per expansion, the new box poses nearest the goal that try the
            final Dubins push to an arrival.
        relocation_retries: When the approach to one of a relocation's face changes, or its
            push, fails in the live world, the search runs again with that face closed at
            that box pose, at most this many times per delivery.
        goal_tolerance: Position tolerance [m] of a delivered box. Defaults to the env's
            (``relopush_gym.envs.state_source.DEFAULT_TOLERANCE``); the expert passes the running
            env's ``StateSource.goal_tolerance`` (``agents.expert.execution_planner``).
        yaw_tolerance: Yaw tolerance [rad] of a delivered box, modulo 90 degrees (likewise).
        fit_safety: A goal arrival may shift by up to ``goal_tolerance - fit_safety`` [m] so
            the car fits between the goal and a wall (see ``push_poses.fit_arrivals``).
        fit_clearance: Extra clearance [m] a fitted arrival keeps from the walls beyond the
            rear corner's swing on the final arc (the box corner swings too: measured 3 mm).
        time_budget_s: Default per-instance planning budget [s].
        reach_time_s: Wall-clock safety cap of one Hybrid A* reaching query [s] (when
            ``hybrid_astar`` is None). Set above the expansion cap's cost so that results do
            not depend on machine load.
        reach_expansions: Expansion cap of one reaching query (when ``hybrid_astar`` is None);
            the binding, deterministic limit (99 % of successful queries need < 4500).
        hybrid_astar: Hybrid A* settings for free driving; ``None`` derives them from r_free,
            reach_time_s and reach_expansions.
        paper_mode: Disable improvements beyond the paper (extended_prereloc, retry_orders).
    """

    r_push: float = 0.29 / math.tan(0.185)
    r_free: float = 0.29 / math.tan(0.28)
    standoff: float = 0.25
    retreat: float = 0.25
    sample_step: float = 0.05
    wall_margin: float = 0.0
    obstacle_margin: float = 0.0
    sweep_tolerance: float = 0.0004
    prerelocation: bool = True
    prereloc_step: float = 0.1
    extended_prereloc: bool = True
    max_prereloc_tries: int = 0
    blocker_removal: bool = True
    through_penalty: float = 2.0
    blocker_spread: float = 0.4
    blocker_step: float = 0.1
    blocker_clearance: float = 0.62
    retry_orders: bool = True
    deep_backtracks: int = 20
    max_parks: int = 4
    park_targets: int = 3
    push_search: bool = True
    push_search_expansions: int = 6000
    push_search_time_s: float = 5.0
    merged_rounds: bool = True
    relocation_search: bool = True
    relocation_cells: int = 300_000
    relocation_shots: int = 128
    relocation_retries: int = 3
    goal_tolerance: float = DEFAULT_TOLERANCE.position
    yaw_tolerance: float = DEFAULT_TOLERANCE.yaw
    fit_safety: float = 0.02
    fit_clearance: float = 0.006
    time_budget_s: float = 10.0
    reach_time_s: float = 1.0
    reach_expansions: int = 6000
    hybrid_astar: HybridAStarConfig | None = None
    paper_mode: bool = False

    def __post_init__(self) -> None:
        require_finite(self, ("r_push", "r_free", "sample_step", "prereloc_step", "blocker_step",
                              "goal_tolerance", "yaw_tolerance", "time_budget_s",
                              "reach_time_s", "push_search_time_s"))
        require_finite(self, ("standoff", "retreat", "wall_margin", "obstacle_margin",
                              "sweep_tolerance", "blocker_clearance", "fit_safety"),
                       strict=False)
        if self.deep_backtracks < 1:
            raise ValueError(f"PlannerConfig.deep_backtracks must be >= 1, "
                             f"got {self.deep_backtracks}")
        if min(self.relocation_cells, self.relocation_shots) < 1:
            raise ValueError(f"PlannerConfig.relocation_cells and relocation_shots must be "
                             f">= 1, got {self.relocation_cells}, {self.relocation_shots}")
        if self.relocation_retries < 0:
            raise ValueError(f"PlannerConfig.relocation_retries must be >= 0, "
                             f"got {self.relocation_retries}")
        if self.push_search_expansions < 1:
            raise ValueError(f"PlannerConfig.push_search_expansions must be >= 1, "
                             f"got {self.push_search_expansions}")
        if self.max_parks < 0 or self.park_targets < 0:
            raise ValueError(f"PlannerConfig.max_parks and park_targets must be >= 0, got "
                             f"{self.max_parks}, {self.park_targets}")
        if self.max_prereloc_tries < 0:
            raise ValueError(f"PlannerConfig.max_prereloc_tries must be >= 0, "
                             f"got {self.max_prereloc_tries}")

    @property
    def use_extended_prereloc(self) -> bool:
        """Whether a dead-end round escalates to the extended prerelocation graph."""
        return self.prerelocation and self.extended_prereloc and not self.paper_mode

    @property
    def use_retry_orders(self) -> bool:
        """Whether a dead end restarts with another first delivery."""
        return self.retry_orders and not self.paper_mode

    def with_(self, **changes: Any) -> PlannerConfig:
        """A copy with ``changes`` applied (validated again)."""
        return replace(self, **changes)
