"""Pieces of the Hybrid A* search (private): the primitive lattice, heuristics, analytic shots."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from planners import _kernels as K
from planners import _search_kernels as SK
from planners import ompl_adapter
from planners.collision import CollisionWorld, Footprint

if TYPE_CHECKING:
    from planners.hybrid_astar import HybridAStarConfig

FloatArray = NDArray[np.float64]
Shot = tuple[FloatArray, NDArray[np.int8], float]


@dataclass(frozen=True, eq=False)
class Lattice:
    """Motion primitives (body-frame samples) and the closed-set discretisation."""

    config: HybridAStarConfig
    prims: FloatArray  # (P, S, 3) samples after the start, the end last
    directions: NDArray[np.int8]  # (P,)
    steer: NDArray[np.int64]  # (P,) curvature index

    @classmethod
    def build(cls, cfg: HybridAStarConfig) -> Lattice:
        """Arcs of length ``cfg.step`` at ``n_steer`` curvatures, forward (and reverse)."""
        kappas = np.linspace(-1.0, 1.0, cfg.n_steer) / cfg.turning_radius
        dirs = [1, -1] if cfg.allow_reverse else [1]
        n_sub = max(1, math.ceil(cfg.step / cfg.check_step - 1e-9))
        s_frac = np.arange(1, n_sub + 1) / n_sub * cfg.step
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
                   np.array(k_out, dtype=np.int64))

    def key_args(self, height: float) -> tuple[float, int, int]:
        """``(1 / xy_resolution, y cells, yaw bins)`` for :func:`_search_kernels.lattice_key`."""
        cfg = self.config
        return 1.0 / cfg.xy_resolution, math.ceil(height / cfg.xy_resolution) + 3, cfg.yaw_bins

    def step_cost(self, prev: int, p: int) -> float:
        """Cost [m] of primitive ``p`` after primitive ``prev`` (-1 at the start)."""
        cfg = self.config
        cost = cfg.step * (cfg.reverse_penalty if self.directions[p] < 0 else 1.0)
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

    def grid(self, goal: FloatArray, world: CollisionWorld, footprint: Footprint) -> FloatArray:
        """Holonomic 8-connected distances [m] to the goal cell; inf where unreachable."""
        res = self.config.heuristic_resolution
        ws = world.workspace
        nx, ny = max(1, math.ceil(ws.width / res)), max(1, math.ceil(ws.height / res))
        gi = min(max(int(goal[0] / res), 0), nx - 1)
        gj = min(max(int(goal[1] / res), 0), ny - 1)
        _, _, obs, bounds = world.kernel_args(footprint)
        r_free = free_radius(footprint)
        key = (gi, gj, obs.tobytes(), bounds.tobytes(), r_free, nx, ny)
        hit = self._grids.get(key)
        if hit is None:
            blocked = SK.blocked_cells(nx, ny, res, obs, bounds, r_free)
            blocked[gi, gj] = False
            hit = SK.grid_dijkstra(blocked, gi, gj, res)
            if len(self._grids) >= self.max_entries:
                self._grids.pop(next(iter(self._grids)))
            self._grids[key] = hit
        return hit

    def get(self, goal: FloatArray, world: CollisionWorld, footprint: Footprint) -> Heuristic:
        """The heuristic towards ``goal`` in ``world`` for ``footprint``."""
        cfg = self.config
        curve = ompl_adapter.distance_to("rs" if cfg.allow_reverse else "dubins", goal,
                                         cfg.turning_radius)
        return Heuristic(self.grid(goal, world, footprint), cfg.heuristic_resolution,
                         math.sqrt(2.0) * cfg.heuristic_resolution, float(goal[0]),
                         float(goal[1]), curve)


@dataclass(frozen=True, eq=False)
class Heuristic:
    """h = max(Euclidean, deflated holonomic grid distance, RS or Dubins length) [m].

    The first two terms are cheap (numba, computed for every child); the curve term costs
    an OMPL call and is added lazily when a node is popped.

    Attributes:
        grid: Holonomic distances [m] to the goal cell (inf = unreachable).
        res: Grid cell size [m].
        slack: Deflation [m] for start/goal offsets inside their cells (one cell diagonal).
        gx: Goal x [m].
        gy: Goal y [m].
        curve: ``f(x, y, yaw)`` RS or Dubins length to the goal [m].
    """

    grid: FloatArray
    res: float
    slack: float
    gx: float
    gy: float
    curve: Callable[[float, float, float], float]

    def cheap(self, pose: FloatArray) -> float:
        """Euclidean and grid terms only."""
        return float(SK.cheap_heuristic(float(pose[0]), float(pose[1]), self.grid, self.res,
                                        self.slack, self.gx, self.gy))

    def full(self, pose: FloatArray, cheap: float) -> float:
        """``cheap`` maxed with the curve term."""
        return max(cheap, self.curve(float(pose[0]), float(pose[1]), float(pose[2])))


KernelArgs = tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_], FloatArray]


def kernel_args(world: CollisionWorld, footprint: Footprint) -> KernelArgs:
    """``(rects, radii, obs, skip, bounds)`` for the collision kernels (nothing skipped)."""
    rects, radii, obs, bounds = world.kernel_args(footprint)
    return rects, radii, obs, np.zeros(world.n_obstacles, dtype=np.bool_), bounds


def _path_free(poses: FloatArray, args: KernelArgs) -> bool:
    return int(K.first_collision_kernel(poses, *args)) < 0


def shoot(
    pose: FloatArray, goal: FloatArray, cfg: HybridAStarConfig, args: KernelArgs
) -> Shot | None:
    """The analytic expansion: an exact RS (or Dubins) curve to the goal, if collision free.

    A coarse check every ~4 ``check_step`` rejects most blocked shots before the full,
    ``check_step``-spaced sampling is built and checked.
    """
    r = cfg.turning_radius
    if cfg.allow_reverse:
        length = ompl_adapter.reeds_shepp_distance(pose, goal, r)
        n = max(1, math.ceil(length / (4.0 * cfg.check_step)))
        coarse = ompl_adapter.reeds_shepp_interpolate(pose, goal, r, np.linspace(0, 1, n + 1))
        if not _path_free(coarse, args):
            return None
        poses, dirs, length = ompl_adapter.reeds_shepp_path(pose, goal, r, cfg.check_step)
    else:
        length, word, seg = _dubins_shortest(pose, goal, r)
        poses = K.dubins_sample(pose, word, seg / r, r, cfg.check_step)
        dirs = np.ones(poses.shape[0], dtype=np.int8)
    if not _path_free(poses, args):
        return None
    return poses, dirs, float(length)


def _dubins_shortest(q0: FloatArray, q1: FloatArray, rho: float) -> tuple[float, int, FloatArray]:
    """Unchecked single-pair Dubins solve: ``(length [m], word, segments [m])``."""
    w, t, p, q = K.dubins_solve(q0[0], q0[1], q0[2], q1[0], q1[1], q1[2], rho)
    seg = np.array([t, p, q]) * rho
    return float(seg.sum()), int(w), seg
