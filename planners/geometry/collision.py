"""Exact footprint collision checks against oriented box squares and the workspace walls.

A :class:`Footprint` is a union of rectangles fixed in the robot's rear-axle frame (the car,
optionally with the pushed box at the bumper). A :class:`CollisionWorld` holds the walls and
the other boxes (as oriented squares, not points: a correction of the original's point
obstacles) and answers batched queries through numba kernels with an exact separating-axis
test. Touching counts as free; any strictly positive overlap is a collision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planners.geometry import _collision_kernels as K
from relopush_gym.specs import BoxSpec, CarSpec, Workspace

FloatArray = NDArray[np.float64]
Rect = tuple[float, float, float, float]


def check_poses(poses: ArrayLike, name: str = "poses") -> FloatArray:
    """Return ``poses`` as a finite, C-contiguous float64 ``(N, 3)`` array.

    Raises:
        ValueError: wrong shape or any NaN/inf (checked before any kernel runs, because OMPL
            and the kernels would otherwise return garbage silently).
    """
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (N, 3), got {p.shape}")
    # a finite sum proves every entry finite (the elementwise test only when it is not);
    # a few poses are summed as Python floats, cheaper than a numpy reduction
    total = sum(p.ravel().tolist()) if p.shape[0] <= 16 else np.add.reduce(p, None)
    if not math.isfinite(total) and not np.isfinite(p).all():
        raise ValueError(f"{name} contains NaN or inf")
    return np.ascontiguousarray(p)


@dataclass(frozen=True, slots=True)
class Footprint:
    """A union of rectangles ``(x_min, x_max, y_min, y_max)`` [m] in the rear-axle frame."""

    rects: tuple[Rect, ...]
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.rects:
            raise ValueError("Footprint needs at least one rectangle")
        for r in self.rects:
            if len(r) != 4 or not all(math.isfinite(v) for v in r):
                raise ValueError(f"Footprint rectangle must be 4 finite numbers, got {r!r}")
            if r[1] <= r[0] or r[3] <= r[2]:
                raise ValueError(f"Footprint rectangle has no area: {r!r}")
        object.__setattr__(self, "_hash", hash(self.rects))

    def __hash__(self) -> int:
        """The rectangles' hash, computed once (worlds look kernel arrays up by footprint)."""
        return self._hash

    @classmethod
    def car(cls, car: CarSpec, margin: float = 0.0) -> Footprint:
        """The car body ``x in [-back, front]``, ``|y| <= width/2``, grown by ``margin`` [m]."""
        hw = car.half_width + margin
        return cls(((-car.back - margin, car.front + margin, -hw, hw),))

    @classmethod
    def pushing(cls, car: CarSpec, box: BoxSpec, margin: float = 0.0) -> Footprint:
        """The car plus the pushed box square just ahead of the bumper, grown by ``margin``."""
        hb = box.size / 2.0 + margin
        body = cls.car(car, margin).rects[0]
        front = (car.front - margin, car.front + box.size + margin, -hb, hb)
        return cls((body, front))

    def as_array(self) -> FloatArray:
        """The rectangles as a ``(R, 4)`` float64 array (kernel layout)."""
        return np.asarray(self.rects, dtype=np.float64).reshape(-1, 4)

    @property
    def reach(self) -> float:
        """Largest distance [m] from the rear axle to any footprint point."""
        a = self.as_array()
        return float(np.max(np.hypot(np.abs(a[:, :2]).max(1), np.abs(a[:, 2:]).max(1))))


_FOOTPRINT_ARGS: dict[tuple[Footprint, float], tuple[FloatArray, FloatArray]] = {}


def _footprint_args(footprint: Footprint, half: float) -> tuple[FloatArray, FloatArray]:
    """``(rects, radii)`` kernel arrays of ``footprint`` against squares of half side ``half``.

    Shared by every world with the same ``half`` (planning builds many worlds).
    """
    hit = _FOOTPRINT_ARGS.get((footprint, half))
    if hit is None:
        rects = footprint.as_array()
        hx, hy = 0.5 * (rects[:, 1] - rects[:, 0]), 0.5 * (rects[:, 3] - rects[:, 2])
        lim = np.hypot(hx, hy) + half * math.sqrt(2.0) + 1e-9
        radii = np.column_stack([0.5 * (rects[:, 0] + rects[:, 1]),
                                 0.5 * (rects[:, 2] + rects[:, 3]), lim,
                                 np.full(len(rects), footprint.reach)])
        hit = (rects, np.ascontiguousarray(radii))
        if len(_FOOTPRINT_ARGS) < 256:
            _FOOTPRINT_ARGS[(footprint, half)] = hit
    return hit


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
        obs.setflags(write=False)
        object.__setattr__(self, "obstacles", obs)
        object.__setattr__(self, "_obs", _packed_obstacles(
            obs, self.box_size / 2.0 + self.obstacle_margin))
        m, ws = self.wall_margin, self.workspace
        object.__setattr__(self, "_bounds", np.array([m, ws.width - m, m, ws.height - m,
                                                      self.sweep_tolerance]))
        object.__setattr__(self, "_none_skipped", np.zeros(len(obs), dtype=np.bool_))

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
        """``(rects, radii, obs, bounds)`` in the kernels' layout (``_collision_kernels``).

        Cached per footprint (the world is immutable), so repeated queries pay no setup.
        """
        hit = self._args.get(footprint)
        if hit is None:
            hit = _footprint_args(footprint, self.box_size / 2.0 + self.obstacle_margin)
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
        arc of ``_collision_kernels.pair_arc``, checked by conservative advancement, so no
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
