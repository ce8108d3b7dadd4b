"""Failure certificates: whether a failed instance is provably infeasible.

An instance is ``provably_infeasible`` when some box cannot reach its goal even alone in the
empty room (walls only), which no planner can fix. The test of one box, all of it in the
empty room and with the swept collision checks:

1. ReloPush plans the box alone (prerelocation included); success means feasible.
2. Every box position reachable by straight pushes (on the 4 faces, ``prereloc_step``
   lattice, any number of them, the car able to stand ``standoff`` behind each push) is a
   start; from each of its 4 pushing sides whose approach pose is free, the Dubins push edge
   to each of the goal's 4 arrival poses is checked (arrivals shifted up to the full goal
   tolerance to fit the walls). Any free edge means feasible.
3. From the box's own position, a forward-only Hybrid A* push (r_push, the pushing footprint,
   ``push_expansions``) runs from each free side to each arrival. A path, or a search that
   stops at its cap, means not proven.

Only when all three find nothing is the box certified. The proof is relative to the planner's
motion model: pushes on faces with the box held at the bumper, turning radius r_push, and the
search lattice of step 2 and 3 (see ``docs/planner.md``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.geometry.collision import CollisionWorld, Footprint
from planners.geometry.dubins import edges_free
from planners.relopush.push_poses import (
    axle_behind,
    contact_offset,
    delivered_mask,
    fit_arrivals,
    vertex_poses,
)
from planners.search.hybrid_astar import HybridAStar, HybridAStarConfig, SearchStatus
from relopush_gym.scenario import Scenario

FloatArray = NDArray[np.float64]


class FailureClass(enum.Enum):
    """Why an instance has no plan."""

    PROVABLY_INFEASIBLE = "provably_infeasible"
    PLANNER_FAILURE = "planner_failure"


@dataclass(frozen=True, slots=True)
class Certificate:
    """The class of a failure, the box that proves infeasibility (if any) and why."""

    failure_class: FailureClass
    box: str | None
    detail: str


def alone(scenario: Scenario, k: int) -> Scenario:
    """The scenario with box ``k`` and its goal only (the car where it starts)."""
    box = scenario.boxes[k]
    name = dict(scenario.assignment)[box.name]
    goal = next(g for g in scenario.goals if g.name == name)
    return replace(scenario, boxes=(box,), goals=(goal,), assignment=((box.name, goal.name),))


class Certifier:
    """Certificates for one planner configuration (keeps its searches and planner warm)."""

    def __init__(self, config: PlannerConfig | None = None, push_expansions: int = 20000,
                 max_positions: int = 2500) -> None:
        from planners.relopush.planner import ReloPushPlanner

        self.config = config or PlannerConfig()
        self.max_positions = max_positions
        self._planner = ReloPushPlanner(self.config)
        self._push = HybridAStar(HybridAStarConfig(
            turning_radius=self.config.r_push, allow_reverse=False,
            max_expansions=push_expansions, time_budget_s=60.0))

    def certify(self, scenario: Scenario) -> Certificate:
        """``PROVABLY_INFEASIBLE`` with the first box that cannot be delivered alone."""
        cfg = self.config
        done = delivered_mask(scenario.box_poses(), scenario.goal_poses(), cfg.goal_tolerance,
                              cfg.yaw_tolerance)
        for k in np.flatnonzero(~done):
            why = self.box_infeasible(scenario, int(k))
            if why is not None:
                return Certificate(FailureClass.PROVABLY_INFEASIBLE, scenario.boxes[k].name, why)
        return Certificate(FailureClass.PLANNER_FAILURE, None,
                           "every box reaches its goal alone in the empty room")

    def _world(self, scenario: Scenario) -> CollisionWorld:
        c = self.config
        return CollisionWorld(scenario.workspace, np.zeros((0, 3)), scenario.box_spec.size,
                              c.wall_margin, c.obstacle_margin, c.sweep_tolerance)

    def box_infeasible(self, scenario: Scenario, k: int) -> str | None:
        """Why box ``k`` cannot reach its goal alone, or None if it can (or is unproven)."""
        one = alone(scenario, k)
        if self._planner.plan(one).success:
            return None
        sc, cfg = scenario, self.config
        world, off = self._world(sc), contact_offset(sc.car, sc.box_spec)
        car_fp, push_fp = Footprint.car(sc.car), Footprint.pushing(sc.car, sc.box_spec)
        goal = sc.goal_poses()[k:k + 1].astype(np.float64)
        arrivals = axle_behind(fit_arrivals(vertex_poses(goal), sc.car, sc.box_spec,
                                            sc.workspace.width, sc.workspace.height,
                                            cfg.wall_margin, cfg.goal_tolerance), off)
        start = sc.box_poses()[k:k + 1].astype(np.float64)
        positions = self._relocations(start[0], world, car_fp, push_fp, off)
        if positions is None:
            return None  # too many positions to be exhaustive
        sides = axle_behind(vertex_poses(positions), off)
        ok = world.poses_free(axle_behind(sides, cfg.standoff), car_fp)
        q0 = np.repeat(sides[ok], 4, axis=0)
        q1 = np.tile(arrivals, (int(ok.sum()), 1))
        if len(q0) and edges_free(q0, q1, cfg.r_push, cfg.sample_step, world, push_fp)[0].any():
            return None
        for q in sides[:4][ok[:4]]:
            for a in arrivals:
                res = self._push.plan(q, a, world, push_fp)
                if res.status in (SearchStatus.FOUND, SearchStatus.BUDGET_EXCEEDED):
                    return None
        return (f"box {sc.boxes[k].name} alone: ReloPush fails, no Dubins push from any of "
                f"{len(positions)} straight-push positions x 4 sides to 4 arrivals, and "
                f"{int(ok[:4].sum())} x 4 forward Hybrid A* pushes exhausted")

    def _relocations(self, box: FloatArray, world: CollisionWorld, car_fp: Footprint,
                     push_fp: Footprint, off: float) -> FloatArray | None:
        """Every box pose reachable by straight pushes on the lattice (None: too many)."""
        cfg, step = self.config, self.config.prereloc_step
        seen = {(0, 0)}
        frontier, out = [(0, 0)], [box.copy()]
        axes = vertex_poses(box[None])[:, 2]
        dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]
        while frontier:
            i, j = frontier.pop()
            centre = self._at(box, axes, i, j, step)
            for d, heading in zip(dirs, axes, strict=True):
                contact = axle_behind(np.array([[*centre[:2], heading]]), off)[0]
                if not world.poses_free(axle_behind(contact, cfg.standoff), car_fp)[0]:
                    continue
                n = 1
                while True:
                    cell = (i + d[0] * n, j + d[1] * n)
                    end = axle_behind(np.array([[*self._at(box, axes, *cell, step)[:2],
                                                 heading]]), off)[0]
                    if not world.path_free(np.vstack([contact, end]), push_fp):
                        break
                    if cell not in seen:
                        seen.add(cell)
                        frontier.append(cell)
                        out.append(self._at(box, axes, *cell, step))
                        if len(out) > self.max_positions:
                            return None
                    n += 1
        return np.array(out)

    @staticmethod
    def _at(box: FloatArray, axes: FloatArray, i: int, j: int, step: float) -> FloatArray:
        """The box pose ``i`` steps along its first face normal and ``j`` along the second."""
        u, v = axes[0], axes[1]
        return np.array([box[0] + step * (i * np.cos(u) + j * np.cos(v)),
                         box[1] + step * (i * np.sin(u) + j * np.sin(v)), box[2]])


__all__ = ["Certificate", "Certifier", "FailureClass", "alone"]
