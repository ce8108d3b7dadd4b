"""Hybrid A* for the car's reaching motions (and forward-only pushes for the baselines).

A lattice search over ``(x, y, yaw)`` cells with constant-curvature motion primitives, an
analytic Reeds-Shepp (reverse allowed) or Dubins (forward only) shot to the exact goal, and
a typed result. Deliberate corrections of the original (relopush_reference.md section 9):
the swept footprint is checked every ``check_step`` metres along each primitive, not only at
primitive ends; the heuristic is real-valued (no int truncation), uses true headings and the
exact footprint's free-space grid; the search has an expansion cap and a deadline.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray

from planners.clock import planning_clock
from planners.geometry import dubins
from planners.geometry.collision import CollisionWorld, Footprint, check_poses
from planners.search import _astar_kernel as AK
from planners.search import _search_kernels as SK
from planners.search.config import HybridAStarConfig, SearchStatus
from planners.search.escape import LazyRun, escape_targets, in_pocket, offers_escapes
from planners.search.support import (
    HeuristicCache,
    KernelArgs,
    Lattice,
    Run,
    SearchState,
    Shot,
    approach_targets,
    kernel_args,
    shot_path,
)
from relopush_gym.specs import Workspace

FloatArray = NDArray[np.float64]
logger = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True, eq=False)
class HybridAStarResult:
    """Outcome of one query.

    Attributes:
        status: Why the search ended.
        path: ``(K, 3)`` rear-axle poses from start to exactly the goal (empty if not FOUND),
            spaced at most ``check_step`` apart.
        directions: ``(K,)`` int8, +1 forward / -1 reverse for the motion from pose k to k+1
            (the last entry repeats the previous one).
        length: Driven length of ``path`` [m] (0 when not FOUND).
        expansions: Nodes expanded.
        time_s: Wall-clock time of the query [s].
    """

    status: SearchStatus
    path: FloatArray
    directions: NDArray[np.int8]
    length: float
    expansions: int
    time_s: float

    @property
    def found(self) -> bool:
        """Whether a path was found."""
        return self.status is SearchStatus.FOUND


@cache
def warm_up() -> None:
    """Load (or JIT-compile) every numba kernel once per process, outside any timed query.

    A cold compilation (once per checkout, cached on disk by numba) takes 15-30 s on the
    2-core machines, loading the cache 0.2-1 s; either would otherwise be charged to the first
    query's time budget. :class:`HybridAStar` calls this on creation.
    """
    world = CollisionWorld(Workspace(2.0, 2.0), np.array([[1.6, 1.6, 0.0]]))
    fp = Footprint(((-0.1, 0.1, -0.1, 0.1),))
    start, goal = np.array([0.4, 0.4, 0.0]), np.array([1.0, 1.2, 1.0])
    for reverse in (True, False):
        for near in (0.0, 10.0):  # both the plain expansion path and an immediate shot
            # (the warm-up uses its own small configs; shot_choice, rs_all etc. compile here)
            cfg = HybridAStarConfig(turning_radius=0.3, allow_reverse=reverse,
                                    max_expansions=20, analytic_near=near, analytic_every=7)
            HybridAStar(cfg, warm=False).plan(start, goal, world, fp)
    search = HybridAStar(HybridAStarConfig(turning_radius=0.3), warm=False)
    escape_targets(goal, search.config, world, search.lattice, kernel_args(world, fp))
    dubins.edges_free(start[None, :], goal[None, :], 0.3, 0.05, world, fp, np.array([[0]]))
    world.first_collision(start, fp)
    world.path_free(start, fp)
    dubins.is_long_path(start, goal, 0.3)


class HybridAStar:
    """Reusable planner: primitives are built once, heuristic grids are cached per goal."""

    def __init__(self, config: HybridAStarConfig | None = None, warm: bool = True) -> None:
        if warm:
            warm_up()
        self.config = config or HybridAStarConfig()
        self.lattice = Lattice.build(self.config)
        self.heuristics = HeuristicCache(self.config)
        self._costs = self.lattice.cost_table()
        self._chunk = 256  # expansions between deadline checks (~1 ms)
        self._initial_nodes = 4096  # node arrays start this big and double when nearly full

    def plan(
        self,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        world: CollisionWorld,
        footprint: Footprint,
        deadline: float | None = None,
    ) -> HybridAStarResult:
        """Plan from ``start`` to exactly ``goal`` (rear-axle poses ``(3,)``).

        Args:
            start: Start pose.
            goal: Goal pose.
            world: Walls and obstacles (remove the boxes the robot may touch beforehand).
            footprint: The swept body (``Footprint.car`` or ``Footprint.pushing``).
            deadline: Optional absolute ``planning_clock()`` value; the search stops at the
                earlier of it and ``config.time_budget_s`` after the call.

        Raises:
            ValueError: NaN/inf or wrongly shaped poses.
        """
        t0 = planning_clock()
        s, g = check_poses(start, "start")[0], check_poses(goal, "goal")[0]
        stop = t0 + self.config.time_budget_s
        if deadline is not None:
            stop = min(stop, deadline)
        if not world.poses_free(s, footprint)[0]:
            return self._fail(SearchStatus.INVALID_START, 0, t0)
        if not world.poses_free(g, footprint)[0]:
            return self._fail(SearchStatus.INVALID_GOAL, 0, t0)
        return self._search(s, g, world, footprint, stop, t0)

    def _fail(self, status: SearchStatus, expansions: int, t0: float) -> HybridAStarResult:
        return HybridAStarResult(status, np.zeros((0, 3)), np.zeros(0, dtype=np.int8), 0.0,
                                 expansions, planning_clock() - t0)

    def _search(
        self, s: FloatArray, g: FloatArray, world: CollisionWorld, footprint: Footprint,
        stop: float, t0: float,
    ) -> HybridAStarResult:
        coll = kernel_args(world, footprint)
        # the goal first: its shot from the start ends a third of the queries, and the
        # approach targets (4 checked straight runs) are only built when it does not
        ends: list[Run | None] = [None]
        targets = np.ascontiguousarray(g[None, :])
        kind, hit = self._start_shot(s, g, world, footprint, coll, targets, ends, 0)
        if kind == 0:
            targets, ends = approach_targets(g, self.config, world, footprint)
            kind, hit = self._start_shot(s, g, world, footprint, coll, targets, ends, 1)
        if kind == 1 and hit is not None:
            return self._finish(hit[0], targets[hit[1]], ends[hit[1]], coll, t0, hit[2])
        if kind == 2:
            targets, ends = approach_targets(g, self.config, world, footprint)
        code, state, targets, runs = self._run(s, g, world, footprint, stop, targets, ends)
        n_exp = 0 if state is None else int(state.cnt[2])
        if code == 2:
            return self._fail(SearchStatus.NO_PATH, n_exp, t0)
        if code != 1 or state is None:
            return self._fail(SearchStatus.BUDGET_EXCEEDED, n_exp, t0)
        t = int(state.cnt[4])
        return self._finish(state, targets[t], runs[t], coll, t0)

    def _start_shot(
        self, s: FloatArray, g: FloatArray, world: CollisionWorld, footprint: Footprint,
        coll: KernelArgs, targets: FloatArray, ends: list[Run | None], first: int,
    ) -> tuple[int, tuple[SearchState, int, Shot] | None]:
        """The search's first step, the shots from the start, before any heuristic grid.

        The search tries them first too (targets in order), once the grid heuristic of the
        start is finite; :meth:`HeuristicCache.reaches` proves that from the shot's own cells,
        so the grid (~0.3 ms) is skipped with the same result. Tries ``targets[first:]``.
        Returns ``(0, None)``: no shot; ``(1, (state, target, shot))``: found, as
        :meth:`_run` would; ``(2, None)``: a shot not proven so: run the search.
        """
        cfg, seg = self.config, np.zeros(5)
        for t in range(first, targets.shape[0]):
            if AK.shot_choice(s, targets[t], cfg.turning_radius, cfg.allow_reverse,
                              cfg.check_step, cfg.shot_candidates, cfg.shot_length_ratio, coll,
                              seg) >= 0:
                break
        else:
            return 0, None
        inv_res, ny, bins = self.lattice.key_args(world.workspace.height)
        n_keys = (math.ceil(world.workspace.width * inv_res) + 3) * ny * bins
        key0 = int(SK.lattice_key(s[0], s[1], s[2], inv_res, ny, bins))
        shot, end = shot_path(s, targets[t], cfg, coll), ends[t]
        poses = shot[0] if end is None else np.vstack([shot[0], end[0][1:]])
        if not 0 <= key0 < n_keys or not self.heuristics.reaches(poses, g, world, footprint):
            return 2, None
        state = SearchState.start(s, 0.0, key0, 1, 1)
        state.cnt[3], state.cnt[4] = 0, t
        return 1, (state, t, shot)

    def _run(
        self, s: FloatArray, g: FloatArray, world: CollisionWorld, footprint: Footprint,
        stop: float, targets: FloatArray, runs: Sequence[Run | None],
    ) -> tuple[int, SearchState | None, FloatArray, list[Run | LazyRun | None]]:
        """The lattice search from ``s`` to ``g``: ``(code, final state, targets, runs)``.

        The escape targets and their runs join after ``escape_after`` expansions. Codes as
        in :mod:`planners.search._astar_kernel`, plus 4 = deadline passed.
        """
        cfg, lat, costs, cap = self.config, self.lattice, self._costs, self.config.max_expansions
        grid = self.heuristics.grid(g, world, footprint)
        res = cfg.heuristic_resolution
        heur = (grid, res, math.sqrt(2.0) * res, g)
        inv_res, ny, bins = lat.key_args(world.workspace.height)
        h0 = float(SK.cheap_heuristic(s[0], s[1], s[2], grid, res, heur[2], g,
                                      cfg.turning_radius))
        if math.isinf(h0):  # the grid heuristic proves the goal unreachable
            return 2, None, targets, list(runs)
        n_keys = (math.ceil(world.workspace.width * inv_res) + 3) * ny * bins
        key0 = int(SK.lattice_key(s[0], s[1], s[2], inv_res, ny, bins))
        if not 0 <= key0 < n_keys:  # rear axle off the lattice (footprint without the axle)
            return 2, None, targets, list(runs)
        state = SearchState.start(s, h0, key0, n_keys,
                                  min(cap * lat.prims.shape[0] + 1, self._initial_nodes))
        params = np.array([cfg.turning_radius, float(cfg.allow_reverse), cfg.analytic_every,
                           cfg.analytic_near, cap, cfg.check_step, cfg.shot_candidates,
                           cfg.shot_length_ratio])
        coll = kernel_args(world, footprint)
        ends: list[Run | LazyRun | None] = list(runs)
        escaped = not offers_escapes(cfg)
        after = 0 if not escaped and in_pocket(g, lat, coll) else cfg.escape_after
        while True:
            if not escaped and state.cnt[2] >= after:
                escaped = True
                targets = self._add_escapes(g, world, coll, targets, ends)
            code = AK.search_chunk(state.nodes, state.heap, state.closed, state.cnt, lat.prims,
                                   costs, coll, heur, (inv_res, ny, bins), params, targets,
                                   self._chunk)
            if code == 5:
                state.grow()
                continue
            if code != 0:
                return code, state, targets, ends
            if planning_clock() > stop:
                return 4, state, targets, ends

    def _add_escapes(self, g: FloatArray, world: CollisionWorld, coll: KernelArgs,
                     targets: FloatArray, ends: list[Run | LazyRun | None]) -> FloatArray:
        """``targets`` with the goal's escape targets appended; their runs join ``ends``."""
        more, lazy = escape_targets(g, self.config, world, self.lattice, coll)
        ends.extend(lazy)
        return np.ascontiguousarray(np.vstack([targets, more]))

    def _finish(
        self, state: SearchState, target: FloatArray,
        end: Run | LazyRun | None, coll: KernelArgs, t0: float, shot: Shot | None = None,
    ) -> HybridAStarResult:
        """The result of a search that ended with node ``cnt[3]``'s shot to ``target``.

        ``shot``: that shot's :func:`shot_path`, where the caller has it already.
        """
        poses = state.nodes[0]
        chain = state.chain(int(state.cnt[3]))
        parts, dirs = [poses[0][None, :]], []
        if chain:
            idx = np.array(chain)
            prim = state.nodes[3][idx]
            parts.append(self.lattice.chain_samples(poses[state.nodes[2][idx]], prim))
            dirs.append(np.repeat(self.lattice.directions[prim], self.lattice.prims.shape[1]))
        length = self.lattice.step * len(chain)
        shot_poses, shot_dirs, shot_len = shot or shot_path(poses[int(state.cnt[3])], target,
                                                            self.config, coll)
        expansions = int(state.cnt[2])
        parts.append(shot_poses[1:])
        dirs.append(shot_dirs[:-1])
        if callable(end):
            end = end()
        if end is not None:  # the run from the approach or escape pose into the goal
            parts.append(end[0][1:])
            dirs.append(end[1][:-1])
            shot_len += end[2]
        arrive = np.concatenate(dirs)  # arrive[k]: motion from pose k to k+1
        last = arrive[-1] if arrive.size else 1  # start == goal: a single pose
        directions = np.append(arrive, last).astype(np.int8)
        path = np.vstack(parts)
        path[:, 2] = (path[:, 2] + np.pi) % (2 * np.pi) - np.pi
        path.setflags(write=False)
        logger.debug("hybrid A*: %d expansions, length %.3f m", expansions, length + shot_len)
        return HybridAStarResult(SearchStatus.FOUND, path, directions, length + shot_len,
                                 expansions, planning_clock() - t0)

