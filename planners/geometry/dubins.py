"""Dubins curves (forward-only, minimum turning radius ``rho``) compiled with numba.

The solver reproduces OMPL's ``DubinsStateSpace`` (word order, ``mod2pi`` guards, unit-radius
integration), so lengths and interpolated poses agree with OMPL to round-off; unlike OMPL's
Python binding it also returns the word and the three segment lengths, which exact sampling
and the push-graph's Long/Short classification need. OMPL is used only in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planners.geometry import dubins_kernels as K
from planners.geometry import edge_kernels as EK
from planners.geometry.collision import CollisionWorld, Footprint, check_poses

FloatArray = NDArray[np.float64]


class DubinsWord(IntEnum):
    """The six Dubins words, numbered in OMPL's ``dubinsPathType`` order."""

    LSL = 0
    RSR = 1
    RSL = 2
    LSR = 3
    RLR = 4
    LRL = 5


@dataclass(frozen=True, slots=True, eq=False)
class DubinsBatch:
    """Shortest Dubins paths for ``N`` pose pairs.

    Attributes:
        length: ``(N,)`` path lengths [m].
        word: ``(N,)`` :class:`DubinsWord` values as int64.
        segments: ``(N, 3)`` lengths of the three segments [m] (arcs and the straight).
    """

    length: FloatArray
    word: NDArray[np.int64]
    segments: FloatArray


def _check_rho(rho: float) -> float:
    if not (math.isfinite(rho) and rho > 0.0):
        raise ValueError(f"turning radius rho must be finite and > 0, got {rho!r}")
    return float(rho)


def _check_step(step: float) -> float:
    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f"sampling step must be finite and > 0, got {step!r}")
    return float(step)


def _pairs(q0: ArrayLike, q1: ArrayLike) -> tuple[FloatArray, FloatArray]:
    a, b = check_poses(q0, "q0"), check_poses(q1, "q1")
    if a.shape != b.shape:
        raise ValueError(f"q0 and q1 must have the same shape, got {a.shape} and {b.shape}")
    return a, b


def shortest(q0: ArrayLike, q1: ArrayLike, rho: float) -> DubinsBatch:
    """Shortest Dubins paths from each ``q0[i]`` to ``q1[i]`` at turning radius ``rho`` [m].

    Raises:
        ValueError: mismatched shapes, NaN/inf poses or a non-positive radius.
    """
    a, b = _pairs(q0, q1)
    r = _check_rho(rho)
    words, segs = K.shortest_batch(a, b, r)
    segs = segs * r
    return DubinsBatch(segs.sum(axis=1), words, segs)


def shortest_one(
    q0: ArrayLike, q1: ArrayLike, rho: float
) -> tuple[float, DubinsWord, FloatArray]:
    """Single-pair :func:`shortest`: ``(length [m], word, segments (3,) [m])``."""
    batch = shortest(q0, q1, rho)
    return float(batch.length[0]), DubinsWord(int(batch.word[0])), batch.segments[0].copy()


def _unit_segments(segments: ArrayLike, rho: float) -> FloatArray:
    seg = np.asarray(segments, dtype=np.float64).reshape(-1)
    if seg.shape != (3,) or not np.all(np.isfinite(seg)) or np.any(seg < 0.0):
        raise ValueError(f"segments must be 3 finite lengths >= 0, got {segments!r}")
    return seg / rho


def sample(
    q0: ArrayLike, word: int, segments: ArrayLike, rho: float, step: float
) -> FloatArray:
    """Poses along a Dubins path at uniform spacing <= ``step`` [m], both ends included.

    Yaw is wrapped to [-pi, pi) (OMPL's SO(2) convention).

    Returns:
        ``(K, 3)`` poses, ``K = ceil(length / step) + 1`` (at least 2).
    """
    start = check_poses(q0, "q0")[0]
    r = _check_rho(rho)
    w = int(DubinsWord(int(word)))
    out: FloatArray = K.dubins_sample(start, w, _unit_segments(segments, r), r, _check_step(step))
    return out


def interpolate(
    q0: ArrayLike, word: int, segments: ArrayLike, rho: float, s: ArrayLike
) -> FloatArray:
    """Poses at arc lengths ``s`` [m] (clipped to the path) along a Dubins path: ``(len(s), 3)``."""
    start = check_poses(q0, "q0")[0]
    r = _check_rho(rho)
    seg = _unit_segments(segments, r)
    arc = np.atleast_1d(np.asarray(s, dtype=np.float64))
    if not np.all(np.isfinite(arc)):
        raise ValueError("arc lengths s contain NaN or inf")
    arc = np.clip(arc, 0.0, float(seg.sum()) * r)
    w = int(DubinsWord(int(word)))
    return np.array([K.dubins_point(start[0], start[1], start[2], w, seg, r, v) for v in arc])


def path(q0: ArrayLike, q1: ArrayLike, rho: float, step: float) -> FloatArray:
    """Convenience: the shortest path from ``q0`` to ``q1`` sampled every <= ``step`` [m]."""
    a, b = _pairs(q0, q1)
    r, st = _check_rho(rho), _check_step(step)
    words, segs = K.shortest_batch(a, b, r)
    # the unit segments as shortest_one and sample pass them on: scaled by rho, then back
    unit = np.ascontiguousarray((segs[0] * r) / r)
    out: FloatArray = K.dubins_sample(a[0], int(words[0]), unit, r, st)
    return out


def edges_free(
    q0s: ArrayLike,
    q1s: ArrayLike,
    rho: float,
    step: float,
    world: CollisionWorld,
    footprint: Footprint,
    ignore: ArrayLike | None = None,
) -> tuple[NDArray[np.bool_], FloatArray]:
    """Solve, sample and collision-check many Dubins edges in one numba kernel.

    Each edge is sampled at uniform spacing <= ``step`` [m] including both ends and every
    sample's footprint is tested (walls and obstacles), stopping at the first collision.

    Args:
        q0s: ``(E, 3)`` start poses (the rear axle).
        q1s: ``(E, 3)`` end poses.
        rho: Turning radius [m].
        step: Maximum spacing of the checked samples [m].
        world: Walls and obstacles.
        footprint: The body swept along each edge.
        ignore: ``(E, k)`` obstacle indices each edge treats as absent, -1 padded (its pushed
            box, its target box).

    Returns:
        ``(free (E,) bool, length (E,) [m])``.
    """
    a, b = _pairs(q0s, q1s)
    r, st = _check_rho(rho), _check_step(step)
    ign = np.full((a.shape[0], 1), -1, dtype=np.int64) if ignore is None else np.asarray(
        ignore, dtype=np.int64)
    if ign.ndim == 1:
        ign = ign[:, None]
    if ign.ndim != 2 or ign.shape[0] != a.shape[0]:
        raise ValueError(f"ignore must have shape (E, k) with E={a.shape[0]}, got {ign.shape}")
    if ign.size and ign.max() >= world.n_obstacles:
        raise ValueError(f"ignore index {ign.max()} out of range ({world.n_obstacles} obstacles)")
    return edges_free_trusted(a, b, r, st, world, footprint, ign)


def edges_free_trusted(
    q0s: FloatArray, q1s: FloatArray, rho: float, step: float, world: CollisionWorld,
    footprint: Footprint, ignore: NDArray[np.int64],
) -> tuple[NDArray[np.bool_], FloatArray]:
    """:func:`edges_free` without the input checks, for the planner's own batches.

    The planner builds ``q0s``, ``q1s`` (finite float64 ``(E, 3)``) and ``ignore`` (int64
    ``(E, k)``, indices of ``world``) itself and passes its config's validated ``rho`` and
    ``step``; the checks (three reductions a call) prove nothing there. Same answer.
    """
    rects, radii, obs, bounds = world.kernel_args(footprint)
    free, length = EK.edges_free_kernel(
        np.ascontiguousarray(q0s), np.ascontiguousarray(q1s), float(rho), float(step), rects,
        radii, obs, bounds, np.ascontiguousarray(ignore))
    return free, length


def first_free(
    starts: ArrayLike, counts: ArrayLike, cand_q0: ArrayLike, q1s: ArrayLike, rho: float,
    step: float, world: CollisionWorld, footprint: Footprint, ignore: ArrayLike,
    need_long: bool = False,
) -> tuple[NDArray[np.int64], FloatArray]:
    """Per edge ``e``, the first free Dubins edge from its run of candidate starts.

    Edge ``e`` tries ``cand_q0[starts[e]:starts[e] + counts[e]]`` in order (optionally only
    Long paths, :func:`is_long_path`), with
    the checks of :func:`edges_free` and the per-edge ``ignore`` ``(E, k)``; the search stops
    at the first free one. Returns ``(candidate index or -1 (E,), length (E,) [m])``.
    """
    q0 = check_poses(cand_q0, "cand_q0")
    q1 = check_poses(q1s, "q1s")
    ign = np.asarray(ignore, dtype=np.int64).reshape(len(q1), -1)
    return first_free_trusted(np.asarray(starts, dtype=np.int64),
                              np.asarray(counts, dtype=np.int64), q0, q1, _check_rho(rho),
                              _check_step(step), world, footprint, ign, need_long)


def first_free_trusted(
    starts: NDArray[np.int64], counts: NDArray[np.int64], cand_q0: FloatArray,
    q1s: FloatArray, rho: float, step: float, world: CollisionWorld, footprint: Footprint,
    ignore: NDArray[np.int64], need_long: bool = False,
) -> tuple[NDArray[np.int64], FloatArray]:
    """:func:`first_free` without the input checks (as :func:`edges_free_trusted`)."""
    rects, radii, obs, bounds = world.kernel_args(footprint)
    best, length = EK.first_free_kernel(
        np.ascontiguousarray(starts, dtype=np.int64), np.ascontiguousarray(counts, dtype=np.int64),
        np.ascontiguousarray(cand_q0), np.ascontiguousarray(q1s), float(rho), float(step),
        need_long, rects, radii, obs, bounds, np.ascontiguousarray(ignore))
    return best, length


def is_long_path_trusted(q0: FloatArray, q1: FloatArray, rho: float) -> NDArray[np.bool_]:
    """:func:`is_long_path` without the input checks (as :func:`edges_free_trusted`)."""
    out: NDArray[np.bool_] = K.long_path_batch(np.ascontiguousarray(q0),
                                               np.ascontiguousarray(q1), float(rho))
    return out


def is_long_path(q0: ArrayLike, q1: ArrayLike, rho: float) -> NDArray[np.bool_]:
    """Shkel/Lim Long-path test: ``|sin a| + |sin b| + sqrt(4 - (cos a + cos b)^2) - d < 0``.

    ``d`` is the distance over ``rho`` and ``a``, ``b`` the headings relative to the line from
    ``q0`` to ``q1`` (relopush_reference.md section 5). Long paths are CSC words whose
    optimal form does not depend on obstacles near the endpoints; ReloPush prerelocates a box
    when its push edge is Short.

    Returns:
        ``(N,)`` bool.
    """
    a, b = _pairs(q0, q1)
    return is_long_path_trusted(a, b, _check_rho(rho))
