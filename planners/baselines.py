"""The paper's baselines: NPR (no prerelocation) and MP (no graph, Hybrid A* pushes).

Both follow ``relopush_reference.md`` section 10 and always run with ``paper_mode`` (no
delivery-order retries, no extended prerelocation). The one deliberate fix is MP's hand-off:
after a delivery the car backs out along its push before the next approach (the original left
it inside the footprint of the box it had just delivered, so every later approach failed).
"""

from __future__ import annotations

from collections.abc import Iterator
from functools import partial

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.plan import SegmentKind
from planners.relopush.episode import EpisodeState, Mover
from planners.relopush.planner import GraphPlanner, Option, ReloPushPlanner
from planners.relopush.push_graph import EdgeBatch, EdgeMotion, PushGraph, Repair
from planners.relopush.push_poses import vertex_poses
from planners.search.hybrid_astar import HybridAStar, HybridAStarConfig, SearchStatus

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def push_search(config: PlannerConfig, max_expansions: int) -> HybridAStar:
    """Forward-only Hybrid A* at the push radius (the baselines' push planner).

    Capped at ``max_expansions`` (the original had no cap): MP runs 16 queries per box per
    round and gets the reaching cap; NPR runs one per invalid edge (hundreds per round) and
    gets a quarter of it, so that one instance fits the benchmark's budget.
    """
    base = config.hybrid_astar or HybridAStarConfig()
    cfg = HybridAStarConfig(**{**{f: getattr(base, f) for f in base.__dataclass_fields__},
                               "turning_radius": config.r_push, "allow_reverse": False,
                               "max_expansions": max_expansions, "time_budget_s": 1.0})
    return HybridAStar(cfg)


class NPRPlanner(ReloPushPlanner):
    """NPR: ReloPush without prerelocation; invalid Dubins edges get a Hybrid A* push."""

    name = "npr"

    def __init__(self, config: PlannerConfig | None = None) -> None:
        super().__init__((config or PlannerConfig()).with_(paper_mode=True, prerelocation=False))
        self._push = push_search(self.config, self.config.reach_expansions // 4)

    def repair(self, mover: Mover, state: EpisodeState, extended: bool) -> Repair | None:
        """Invalid edges (Short or Long) become forward Hybrid A* pushes where one exists."""
        boxes = state.boxes.copy()

        def astar_edges(graph: PushGraph, batch: EdgeBatch, invalid: IntArray
                        ) -> dict[int, EdgeMotion]:
            out: dict[int, EdgeMotion] = {}
            for e in invalid:
                keep = np.ones(len(boxes), dtype=bool)
                keep[[i for i in batch.ignore[e] if i >= 0]] = False
                res = mover.plan_reach(batch.q0[e], batch.q1[e], boxes[keep], mover.push_fp,
                                       self._push)
                if res.status is SearchStatus.FOUND:
                    path = np.asarray(res.path, dtype=np.float64).copy()
                    path[0], path[-1] = batch.q0[e], batch.q1[e]
                    out[int(e)] = EdgeMotion(batch.q0[e], batch.q1[e], float(res.length),
                                             path=path)
            return out

        return astar_edges


class MPPlanner(GraphPlanner):
    """MP: per round, a forward Hybrid A* push from each side of each box to each arrival."""

    name = "mp"

    def __init__(self, config: PlannerConfig | None = None) -> None:
        super().__init__((config or PlannerConfig()).with_(paper_mode=True))
        self._push = push_search(self.config, self.config.reach_expansions)

    def options(self, mover: Mover, state: EpisodeState) -> Iterator[Option]:
        """All 16 pushes of every remaining box, shortest first (no graph, no blockers)."""
        entries: list[tuple[float, int, FloatArray]] = []
        for n in np.flatnonzero(~state.delivered):
            keep = np.arange(len(state.boxes)) != n
            goal_sides = self._goal_sides[4 * n: 4 * n + 4]
            for side in vertex_poses(state.boxes[n]):
                q0 = mover.contact(side[:2], float(side[2]))
                for arrive in goal_sides:
                    q1 = mover.contact(arrive[:2], float(arrive[2]))
                    res = mover.plan_reach(q0, q1, state.boxes[keep], mover.push_fp, self._push)
                    if res.status is SearchStatus.FOUND:
                        path = np.asarray(res.path, dtype=np.float64).copy()
                        path[0], path[-1] = q0, q1
                        entries.append((float(res.length), int(n), path))
        for _, box, path in sorted(entries, key=lambda e: e[0]):
            yield partial(self._deliver, mover, box=box, path=path)

    @staticmethod
    def _deliver(mover: Mover, state: EpisodeState, *, box: int, path: FloatArray) -> None:
        mover.approach(state, box, path[0])
        mover.push(state, box, SegmentKind.DELIVER, path)
        state.delivered[box] = True
        state.order.append(mover.scenario.boxes[box].name)


__all__ = ["MPPlanner", "NPRPlanner", "push_search"]
