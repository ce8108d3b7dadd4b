"""Pieces of the Hybrid A* search (private): the primitive lattice, heuristics, analytic shots."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planners.geometry import dubins_kernels as K
from planners.geometry import reeds_shepp as RS
from planners.geometry.collision import CollisionWorld, Footprint
from planners.search import _astar_kernel as AK
from planners.search import _grid_kernels as GK
from planners.search import _search_kernels as SK
from planners.search.config import HybridAStarConfig

FloatArray = NDArray[np.float64]
Shot = tuple[FloatArray, NDArray[np.int8], float]
Run = tuple[FloatArray, NDArray[np.int8], float]  # a target's run into the goal: poses
#: (n+1, 3) from the target to the goal, directions (n+1,), length [m]


@dataclass(frozen=True, eq=False)
class Lattice:
    """Motion primitives (body-frame samples) and the closed-set discretisation."""

    config: HybridAStarConfig
    prims: FloatArray  # (P, S, 3) samples after the start, the end last
    directions: NDArray[np.int8]  # (P,)
    steer: NDArray[np.int64]  # (P,) curvature index
    step: float  # arc length of every primitive [m]

    @classmethod
    def build(
        cls, cfg: HybridAStarConfig, dirs: tuple[int, ...] | None = None,
        step: float | None = None,
    ) -> Lattice:
        """Arcs of length ``step`` (default ``cfg.step``) at ``n_steer`` curvatures.

        ``dirs`` defaults to forward (and reverse when ``cfg.allow_reverse``).
        """
        kappas = np.linspace(-1.0, 1.0, cfg.n_steer) / cfg.turning_radius
        if dirs is None:
            dirs = (1, -1) if cfg.allow_reverse else (1,)
        step = cfg.step if step is None else step
        n_sub = max(1, math.ceil(step / cfg.check_step - 1e-9))
        s_frac = np.arange(1, n_sub + 1) / n_sub * step
        prims, d_out, k_out = [], [], []
        for d in dirs:
            for ki, k in enumerate(kappas):
                s = d * s_frac
                yaw = k * s
                x = s if k == 0.0 else np.sin(yaw) / k
                y = np.zeros_like(s) if k == 0.0 else (1.0 - np.cos(yaw)) / k
                prims.append(np.column_stack([x, y, yaw]))
                d_out.append(d)
                k_out.append(ki)
        return cls(cfg, np.ascontiguousarray(np.array(prims)), np.array(d_out, dtype=np.int8),
                   np.array(k_out, dtype=np.int64), float(step))

    def key_args(self, height: float) -> tuple[float, int, int]:
        """``(1 / xy_resolution, y cells, yaw bins)`` for :func:`_search_kernels.lattice_key`."""
        cfg = self.config
        return 1.0 / cfg.xy_resolution, math.ceil(height / cfg.xy_resolution) + 3, cfg.yaw_bins

    def cost_table(self) -> FloatArray:
        """``(P + 1, P)`` step costs: row ``prev + 1`` (row 0 = start), column ``p``."""
        n = self.prims.shape[0]
        return np.array([[self.step_cost(prev, p) for p in range(n)] for prev in range(-1, n)])

    def step_cost(self, prev: int, p: int) -> float:
        """Cost [m] of primitive ``p`` after primitive ``prev`` (-1 at the start)."""
        cfg = self.config
        cost = self.step * (cfg.reverse_penalty if self.directions[p] < 0 else 1.0)
        if prev >= 0:
            if self.directions[p] != self.directions[prev]:
                cost += cfg.direction_switch_penalty
            if self.steer[p] != self.steer[prev]:
                cost += cfg.steer_change_penalty
        return cost

    def world_samples(self, pose: FloatArray, p: int) -> FloatArray:
        """World poses of primitive ``p``'s samples started at ``pose``: ``(S, 3)``."""
        local = self.prims[p]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        x = pose[0] + c * local[:, 0] - s * local[:, 1]
        y = pose[1] + s * local[:, 0] + c * local[:, 1]
        return np.column_stack([x, y, pose[2] + local[:, 2]])


    def chain_samples(self, starts: FloatArray, prims: NDArray[np.int64]) -> FloatArray:
        """:meth:`world_samples` of primitive ``prims[k]`` from ``starts[k]``, concatenated.

        ``(K S, 3)``, with the same arithmetic (``math`` trig per start), so the poses are
        the same to the bit as K calls of :meth:`world_samples`.
        """
        c = np.array([math.cos(t) for t in starts[:, 2]])[:, None]
        s = np.array([math.sin(t) for t in starts[:, 2]])[:, None]
        local = self.prims[prims]
        out = np.empty(local.shape)
        out[..., 0] = starts[:, 0, None] + c * local[..., 0] - s * local[..., 1]
        out[..., 1] = starts[:, 1, None] + s * local[..., 0] + c * local[..., 1]
        out[..., 2] = starts[:, 2, None] + local[..., 2]
        return out.reshape(-1, 3)


def free_radius(footprint: Footprint) -> float:
    """Radius [m] of the largest disk about the rear axle inside the footprint (0 if none)."""
    best = 0.0
    for x0, x1, y0, y1 in footprint.rects:
        if x0 <= 0.0 <= x1 and y0 <= 0.0 <= y1:
            best = max(best, min(-x0, x1, -y0, y1))
    return best


class HeuristicCache:
    """Per-goal heuristics, caching the holonomic grid per (goal cell, world, footprint)."""

    def __init__(self, config: HybridAStarConfig, max_entries: int = 64) -> None:
        self.config = config
        self.max_entries = max_entries
        self._grids: dict[tuple[object, ...], FloatArray] = {}

    def _cells(self, goal: FloatArray, world: CollisionWorld) -> tuple[int, int, int, int]:
        """``(nx, ny, gi, gj)``: the grid's size and the goal's cell."""
        res = self.config.heuristic_resolution
        ws = world.workspace
        nx, ny = max(1, math.ceil(ws.width / res)), max(1, math.ceil(ws.height / res))
        gi = min(max(int(goal[0] / res), 0), nx - 1)
        gj = min(max(int(goal[1] / res), 0), ny - 1)
        return nx, ny, gi, gj

    def reaches(self, poses: FloatArray, goal: FloatArray, world: CollisionWorld,
                footprint: Footprint) -> bool:
        """Whether :meth:`grid` is surely finite at ``poses[0]``.

        True when the poses (rear axle, at most one cell apart, ending at ``goal``) run
        through open cells only (``_grid_kernels.path_cells_open``). Costs microseconds
        where the grid costs ~0.3 ms.
        """
        nx, ny, gi, gj = self._cells(goal, world)
        _, _, obs, bounds = world.kernel_args(footprint)
        res = self.config.heuristic_resolution
        return bool(GK.path_cells_open(np.ascontiguousarray(poses), res, nx, ny, gi, gj, obs,
                                       bounds, free_radius(footprint)))

    def grid(self, goal: FloatArray, world: CollisionWorld, footprint: Footprint) -> FloatArray:
        """Holonomic 8-connected distances [m] to the goal cell; inf where unreachable."""
        res = self.config.heuristic_resolution
        nx, ny, gi, gj = self._cells(goal, world)
        _, _, obs, bounds = world.kernel_args(footprint)
        r_free = free_radius(footprint)
        key = (gi, gj, obs.tobytes(), bounds.tobytes(), r_free, nx, ny)
        hit = self._grids.get(key)
        if hit is None:
            blocked = GK.blocked_cells(nx, ny, res, obs, bounds, r_free)
            blocked[gi, gj] = False
            hit = GK.grid_dijkstra(blocked, gi, gj, res)
            if len(self._grids) >= self.max_entries:
                self._grids.pop(next(iter(self._grids)))
            self._grids[key] = hit
        return hit



KernelArgs = tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_], FloatArray]


def kernel_args(world: CollisionWorld, footprint: Footprint) -> KernelArgs:
    """``(rects, radii, obs, skip, bounds)`` for the collision kernels (nothing skipped)."""
    rects, radii, obs, bounds = world.kernel_args(footprint)
    return rects, radii, obs, np.zeros(world.n_obstacles, dtype=np.bool_), bounds


@dataclass(eq=False)
class SearchState:
    """Preallocated arrays of one search (see :mod:`planners.search._astar_kernel`)."""

    nodes: tuple[FloatArray, FloatArray, NDArray[np.int64], NDArray[np.int64], FloatArray,
                 NDArray[np.bool_], NDArray[np.int64]]
    heap: tuple[FloatArray, FloatArray, NDArray[np.int64]]
    closed: NDArray[np.bool_]
    cnt: NDArray[np.int64]

    @classmethod
    def start(cls, pose: FloatArray, h0: float, key0: int, n_keys: int,
              capacity: int) -> SearchState:
        """A state holding only the start node."""
        nodes = (np.empty((capacity, 3)), np.empty(capacity), np.empty(capacity, np.int64),
                 np.empty(capacity, np.int64), np.empty(capacity),
                 np.empty(capacity, np.bool_), np.empty(capacity, np.int64))
        nodes[0][0], nodes[1][0], nodes[2][0], nodes[3][0] = pose, 0.0, -1, -1
        nodes[4][0], nodes[5][0], nodes[6][0] = h0, False, key0
        heap = (np.empty(2 * capacity), np.empty(2 * capacity), np.empty(2 * capacity, np.int64))
        heap[0][0], heap[1][0], heap[2][0] = h0, 0.0, 0
        return cls(nodes, heap, np.zeros(n_keys, np.bool_), np.array([1, 1, 0, -1, 0], np.int64))

    def grow(self) -> None:
        """Double the node and heap arrays (the kernel asks when they are nearly full)."""
        def bigger(a: np.ndarray) -> np.ndarray:
            out = np.empty((2 * a.shape[0],) + a.shape[1:], dtype=a.dtype)
            out[: a.shape[0]] = a
            return out

        self.nodes = tuple(bigger(a) for a in self.nodes)  # type: ignore[assignment]
        self.heap = tuple(bigger(a) for a in self.heap)  # type: ignore[assignment]

    def chain(self, node: int) -> list[int]:
        """Node indices from the start's first child to ``node``."""
        out = []
        while node > 0:
            out.append(node)
            node = int(self.nodes[2][node])
        return out[::-1]


def shot_path(
    pose: FloatArray, goal: FloatArray, cfg: HybridAStarConfig, coll: KernelArgs
) -> Shot:
    """The analytic curve the search accepted, sampled every <= ``check_step``.

    Repeats :func:`planners.search._astar_kernel.shot_choice` (deterministic), so it is the same
    collision-free RS or Dubins curve. RS samples include every segment end, so each cusp is
    an exact pose.

    Raises:
        RuntimeError: if no candidate is free (cannot happen after the search accepted it).
    """
    r, seg = cfg.turning_radius, np.zeros(5)
    ptype = AK.shot_choice(pose, goal, r, cfg.allow_reverse, cfg.check_step,
                           cfg.shot_candidates, cfg.shot_length_ratio, coll, seg)
    if ptype < 0:
        raise RuntimeError("the accepted analytic shot is not collision free on replay")
    if cfg.allow_reverse:
        poses, dirs = RS.rs_sample(pose, ptype, seg, r, cfg.check_step)
        return poses, dirs, float(np.abs(seg).sum() * r)
    poses = K.dubins_sample(pose, ptype, seg[:3].copy(), r, cfg.check_step)
    if seg[:3].sum() == 0.0:  # already at the goal: one pose, as for Reeds-Shepp
        poses = poses[:1]
    return poses, np.ones(poses.shape[0], dtype=np.int8), float(seg[:3].sum() * r)


def approach_targets(
    g: FloatArray, cfg: HybridAStarConfig, world: CollisionWorld, footprint: Footprint
) -> tuple[FloatArray, list[Run | None]]:
    """Shot targets (the goal, then approach poses) and each one's final straight run.

    With reversing allowed, an approach pose lies ``d`` behind the goal (driven in
    forward) or ``d`` ahead (backed in); it is kept only if the straight run is free.
    """
    targets = [g]
    ends: list[Run | None] = [None]
    if not cfg.allow_reverse or not cfg.goal_approach:
        return np.ascontiguousarray(np.array(targets)), ends
    u = np.array([math.cos(g[2]), math.sin(g[2]), 0.0])
    dists = sorted(cfg.goal_approach)
    rects, radii, obs, bounds = world.kernel_args(footprint)
    runs, count, free = SK.approach_runs(np.ascontiguousarray(g), u, np.array(dists),
                                         cfg.check_step, rects, radii, obs,
                                         world.skip_mask(None), bounds)
    for k in np.flatnonzero(free):  # run 2 j: from behind (driven forward), 2 j + 1: ahead
        side = 1 if k % 2 else -1
        targets.append(g + side * dists[k // 2] * u)
        run = runs[k, : count[k]]
        ends.append((run, np.full(count[k], -side, dtype=np.int8),
                     float(np.hypot(*(run[-1, :2] - run[0, :2])))))
    return np.ascontiguousarray(np.array(targets)), ends
