"""Exact footprint collision checks against oriented box squares and the workspace walls.

A :class:`Footprint` (:mod:`planners.geometry.footprint`) is a union of rectangles in the
robot's rear-axle frame (the car, optionally with the pushed box at the bumper). A
:class:`CollisionWorld` holds the walls and the other boxes (as oriented squares, not points:
a correction of the original's point obstacles) and answers batched queries through numba
kernels with an exact separating-axis test. Touching counts as free; any strictly positive
overlap is a collision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planners.geometry import collision_kernels as K
from planners.geometry.footprint import Footprint, Rect, check_poses, footprint_args
from relopush_gym.specs import Workspace

__all__ = ["CollisionWorld", "Footprint", "Rect", "check_poses"]

FloatArray = NDArray[np.float64]


def _packed_obstacles(obs: FloatArray, half: float) -> FloatArray:
    """The kernels' ``(M, 5)`` obstacle rows ``(x, y, cos yaw, sin yaw, half side)``."""
    packed = np.empty((len(obs), 5))
    packed[:, :2] = obs[:, :2]
    packed[:, 2] = np.cos(obs[:, 2])
    packed[:, 3] = np.sin(obs[:, 2])
    packed[:, 4] = half
    return packed


@dataclass(frozen=True, eq=False)
class CollisionWorld:
    """Walls plus box obstacles, queried with a :class:`Footprint`.

    Attributes:
        workspace: The walled rectangle ``[0, width] x [0, height]`` [m].
        obstacles: ``(M, 3)`` box centre poses [m, m, rad] (stored read-only).
        box_size: Side of each obstacle square [m].
        wall_margin: The footprint must stay this far inside the walls [m].
        obstacle_margin: Each obstacle square grows by this much on every side [m].
        sweep_tolerance: With > 0, :meth:`path_free` and the edge and search kernels check
            the continuous motion between samples (conservative advancement), allowing at
            most this much penetration [m] anywhere; 0 checks only the samples.
    """

    workspace: Workspace
    obstacles: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    box_size: float = 0.15
    wall_margin: float = 0.0
    obstacle_margin: float = 0.0
    sweep_tolerance: float = 0.0
    _obs: FloatArray = field(init=False, repr=False)
    _bounds: FloatArray = field(init=False, repr=False)
    _none_skipped: NDArray[np.bool_] = field(init=False, repr=False)
    _args: dict[Footprint, tuple[FloatArray, FloatArray]] = field(
        init=False, repr=False, default_factory=dict)
    _masks: dict[tuple[int, ...], NDArray[np.bool_]] = field(
        init=False, repr=False, default_factory=dict)

    def __post_init__(self) -> None:
        obs = np.array(self.obstacles, dtype=np.float64).reshape(-1, 3)
        # a finite sum proves every entry finite (the elementwise test only when it is not)
        total = sum(obs.ravel().tolist()) if obs.shape[0] <= 16 else np.add.reduce(obs, None)
        if not math.isfinite(total) and not np.isfinite(obs).all():
            raise ValueError("CollisionWorld.obstacles contains NaN or inf")
        for name in ("box_size", "wall_margin", "obstacle_margin", "sweep_tolerance"):
            v = getattr(self, name)
            if not math.isfinite(v) or v < 0.0:
                raise ValueError(f"CollisionWorld.{name} must be finite and >= 0, got {v!r}")
        if self.box_size <= 0.0:
            raise ValueError("CollisionWorld.box_size must be > 0")
        self._derive(obs)

    def _derive(self, obs: FloatArray) -> None:
        """Store ``obs`` read-only and the kernels' arrays derived from it (frozen: dict)."""
        obs.setflags(write=False)
        m, ws = self.wall_margin, self.workspace
        self.__dict__.update(
            obstacles=obs, _obs=_packed_obstacles(obs, self.box_size / 2.0 + self.obstacle_margin),
            _bounds=np.array([m, ws.width - m, m, ws.height - m, self.sweep_tolerance]),
            _none_skipped=np.zeros(len(obs), dtype=np.bool_))

    @classmethod
    def trusted(cls, workspace: Workspace, obstacles: FloatArray, box_size: float,
                wall_margin: float, obstacle_margin: float,
                sweep_tolerance: float) -> CollisionWorld:
        """A world without the constructor's checks, for a planner's own box layouts.

        ``obstacles`` ``(M, 3)`` are finite poses the planner computed and the sizes and
        margins come from a validated ``PlannerConfig`` and ``BoxSpec``; planning builds a
        world per layout, where the checks and the dataclass machinery were half the cost.
        """
        world = object.__new__(cls)
        world.__dict__.update(workspace=workspace, box_size=box_size, wall_margin=wall_margin,
                              obstacle_margin=obstacle_margin,
                              sweep_tolerance=sweep_tolerance, _args={}, _masks={})
        world._derive(np.array(obstacles, dtype=np.float64).reshape(-1, 3))
        return world

    @property
    def n_obstacles(self) -> int:
        """Number of obstacle boxes."""
        return int(self.obstacles.shape[0])

    def without(self, indices: ArrayLike) -> CollisionWorld:
        """A copy with the obstacles at ``indices`` removed (e.g. the pushed box)."""
        idx = np.atleast_1d(np.asarray(indices, dtype=np.int64))
        if idx.size and (idx.min() < -self.n_obstacles or idx.max() >= self.n_obstacles):
            raise ValueError(f"obstacle index out of range 0..{self.n_obstacles - 1}: {idx}")
        keep = np.ones(self.n_obstacles, dtype=bool)
        keep[idx] = False
        return self._replace(self.obstacles[keep])

    def with_obstacles(self, poses: ArrayLike) -> CollisionWorld:
        """A copy with extra obstacle boxes ``(k, 3)`` appended (new indices at the end)."""
        extra = check_poses(poses, "obstacle poses")
        return self._replace(np.vstack([self.obstacles, extra]))

    def _replace(self, obstacles: FloatArray) -> CollisionWorld:
        return CollisionWorld(self.workspace, obstacles, self.box_size, self.wall_margin,
                              self.obstacle_margin, self.sweep_tolerance)

    def kernel_args(
        self, footprint: Footprint
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(rects, radii, obs, bounds)`` in the kernels' layout (``collision_kernels``).

        Cached per footprint (the world is immutable), so repeated queries pay no setup.
        """
        hit = self._args.get(footprint)
        if hit is None:
            hit = footprint_args(footprint, self.box_size / 2.0 + self.obstacle_margin)
            self._args[footprint] = hit
        return hit[0], hit[1], self._obs, self._bounds

    def skip_mask(self, ignore: ArrayLike | None) -> NDArray[np.bool_]:
        """The kernels' ``(M,)`` skip mask of the obstacle indices ``ignore`` (-1 skipped)."""
        return self._skip(ignore)

    def _skip(self, ignore: ArrayLike | None) -> NDArray[np.bool_]:
        """The skip mask of ``ignore``, cached per world for the usual short lists of ints.

        Planning asks for the same few masks (the pushed box, the released box) thousands
        of times per plan; the kernels only read them.
        """
        if ignore is None:
            return self._none_skipped
        key = tuple(ignore) if type(ignore) is list and len(ignore) <= 4 else None
        if key is not None:
            hit = self._masks.get(key)
            if hit is not None:
                return hit
            if all(type(k) is int for k in key):  # the usual case: no array round trip
                return self._int_mask(key)
        skip = np.zeros(self.n_obstacles, dtype=np.bool_)
        idx = np.atleast_1d(np.asarray(ignore, dtype=np.int64))
        idx = idx[idx >= 0]
        if idx.size and idx.max() >= self.n_obstacles:
            raise ValueError(f"ignore index out of range 0..{self.n_obstacles - 1}: {idx}")
        skip[idx] = True
        if key is not None and all(isinstance(k, int) for k in key):
            self._masks[key] = skip
        return skip

    def _int_mask(self, key: tuple[int, ...]) -> NDArray[np.bool_]:
        """The cached skip mask of a few plain int indices (negative ones skipped)."""
        skip = np.zeros(self.n_obstacles, dtype=np.bool_)
        for k in key:
            if k >= self.n_obstacles:
                raise ValueError(f"ignore index out of range 0..{self.n_obstacles - 1}: {k}")
            if k >= 0:
                skip[k] = True
        self._masks[key] = skip
        return skip

    def poses_free(
        self, poses: ArrayLike, footprint: Footprint, ignore: ArrayLike | None = None
    ) -> NDArray[np.bool_]:
        """Per pose: inside the walls (less ``wall_margin``) and clear of every obstacle.

        Args:
            poses: ``(N, 3)`` or ``(3,)`` rear-axle poses.
            footprint: The body to place at each pose.
            ignore: Optional obstacle indices to treat as absent (-1 entries are skipped).

        Returns:
            ``(N,)`` bool, True = free.
        """
        return self.trusted_poses_free(check_poses(poses), footprint, ignore)

    def first_collision(
        self, poses: ArrayLike, footprint: Footprint, ignore: ArrayLike | None = None
    ) -> int:
        """Index of the first non-free pose along ``poses``, or -1 if all are free."""
        p = check_poses(poses)
        rects, radii, obs, bounds = self.kernel_args(footprint)
        return int(K.first_collision_kernel(p, rects, radii, obs, self._skip(ignore), bounds))

    def path_free(
        self, poses: ArrayLike, footprint: Footprint, ignore: ArrayLike | None = None
    ) -> bool:
        """Whether the path through ``poses`` is free.

        With ``sweep_tolerance`` > 0 the motion between samples counts too: each step is the
        arc of ``collision_kernels.pair_arc``, checked by conservative advancement, so no
        pose on it penetrates anything by more than the tolerance. With 0, every sample is
        checked (every 4th and the last first, so a collision is found about 4x sooner than
        by :meth:`first_collision`), and nothing between samples.
        """
        return self.trusted_path_free(check_poses(poses), footprint, ignore)

    def trusted_path_free(
        self, poses: FloatArray, footprint: Footprint, ignore: ArrayLike | None = None
    ) -> bool:
        """:meth:`path_free` without the input checks, for the planner's own paths.

        ``poses`` must be a finite float64 ``(N, 3)`` array the planner built (samples of
        its own curves and searches), so :func:`check_poses` (a reduction and two copies
        per call, thousands of calls per plan) proves nothing there; the answer is the same.
        """
        p = np.ascontiguousarray(poses)
        rects, radii, obs, bounds = self.kernel_args(footprint)
        if self.sweep_tolerance > 0.0:
            return bool(K.swept_path_free(p, rects, radii, obs, self._skip(ignore), bounds))
        return bool(K.all_free_kernel(p, rects, radii, obs, self._skip(ignore), bounds))

    def trusted_poses_free(self, poses: FloatArray, footprint: Footprint,
                           ignore: ArrayLike | None = None) -> NDArray[np.bool_]:
        """:meth:`poses_free` without the input checks (as :meth:`trusted_path_free`)."""
        rects, radii, obs, bounds = self.kernel_args(footprint)
        out: NDArray[np.bool_] = K.poses_free_kernel(np.ascontiguousarray(poses), rects, radii,
                                                     obs, self._skip(ignore), bounds)
        return out
