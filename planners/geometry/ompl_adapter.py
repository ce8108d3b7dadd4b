"""The only module that imports OMPL: Dubins and Reeds-Shepp distances and interpolation.

OMPL's Python binding (nanobind, ompl 2.0.1) exposes ``distance`` and ``interpolate`` but
no word or segment lengths, and every ``interpolate`` re-solves the curve (about 1-3 us per
call). Two binding traps are handled here:

* SO(2) bounds are [-pi, pi): a yaw of exactly +pi fails ``satisfiesBounds``, so every yaw is
  wrapped to [-pi, pi) before it reaches OMPL.
* NaN/inf poses give garbage (8.99e307 distances, ``satisfiesBounds(NaN) == True``), so they
  are rejected with ``ValueError`` first.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ompl import base as ob

from planners.geometry.collision import check_poses

FloatArray = NDArray[np.float64]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _check_rho(rho: float) -> float:
    if not (math.isfinite(rho) and rho > 0.0):
        raise ValueError(f"turning radius rho must be finite and > 0, got {rho!r}")
    return float(rho)


@lru_cache(maxsize=16)
def _space(kind: str, rho: float) -> tuple[Any, Any, Any, Any]:
    """A cached OMPL state space and three scratch states (``from``, ``to``, ``out``)."""
    space = ob.DubinsStateSpace(rho) if kind == "dubins" else ob.ReedsSheppStateSpace(rho)
    return space, space.allocState(), space.allocState(), space.allocState()


def _set(state: Any, q: NDArray[np.float64]) -> None:
    state.setX(float(q[0]))
    state.setY(float(q[1]))
    state.setYaw(_wrap(float(q[2])))


def _single(q: ArrayLike, name: str) -> FloatArray:
    p = check_poses(q, name)
    if p.shape[0] != 1:
        raise ValueError(f"{name} must be a single pose of shape (3,), got {p.shape}")
    return p[0]


def _distance(kind: str, q0: ArrayLike, q1: ArrayLike, rho: float) -> float:
    space, a, b, _ = _space(kind, _check_rho(rho))
    _set(a, _single(q0, "q0"))
    _set(b, _single(q1, "q1"))
    return float(space.distance(a, b))


def dubins_distance(q0: ArrayLike, q1: ArrayLike, rho: float) -> float:
    """OMPL's shortest forward-only (Dubins) path length [m] between two poses."""
    return _distance("dubins", q0, q1, rho)


def reeds_shepp_distance(q0: ArrayLike, q1: ArrayLike, rho: float) -> float:
    """OMPL's shortest forward/reverse (Reeds-Shepp) path length [m] between two poses."""
    return _distance("rs", q0, q1, rho)


def _interpolate(kind: str, q0: ArrayLike, q1: ArrayLike, rho: float, t: ArrayLike) -> FloatArray:
    space, a, b, out = _space(kind, _check_rho(rho))
    _set(a, _single(q0, "q0"))
    _set(b, _single(q1, "q1"))
    ts = np.atleast_1d(np.asarray(t, dtype=np.float64))
    if not np.all(np.isfinite(ts)) or ts.min(initial=0.0) < 0.0 or ts.max(initial=0.0) > 1.0:
        raise ValueError("interpolation fractions t must be finite and within [0, 1]")
    res = np.empty((ts.size, 3))
    for i, v in enumerate(ts):
        space.interpolate(a, b, float(v), out)
        res[i] = out.getX(), out.getY(), out.getYaw()
    return res


def dubins_interpolate(q0: ArrayLike, q1: ArrayLike, rho: float, t: ArrayLike) -> FloatArray:
    """Poses at fractions ``t`` in [0, 1] of the Dubins path length: ``(len(t), 3)``."""
    return _interpolate("dubins", q0, q1, rho, t)


def reeds_shepp_interpolate(q0: ArrayLike, q1: ArrayLike, rho: float, t: ArrayLike) -> FloatArray:
    """Poses at fractions ``t`` in [0, 1] of the Reeds-Shepp path length: ``(len(t), 3)``."""
    return _interpolate("rs", q0, q1, rho, t)


def _motion_sign(space: Any, a: Any, b: Any, out: Any, t: float, h: float) -> int:
    """Sign of the motion just after fraction ``t`` (just before it when ``t`` is 1)."""
    t0, t1 = (t, min(t + h, 1.0)) if t < 1.0 else (1.0 - h, 1.0)
    space.interpolate(a, b, t0, out)
    x0, y0, yaw = out.getX(), out.getY(), out.getYaw()
    space.interpolate(a, b, t1, out)
    along = (out.getX() - x0) * math.cos(yaw) + (out.getY() - y0) * math.sin(yaw)
    return -1 if along < 0.0 else 1


def _find_cusp(space: Any, a: Any, b: Any, out: Any, lo: float, hi: float, h: float) -> float:
    """Bisect for the fraction where the motion sign flips inside ``(lo, hi]``."""
    s_lo = _motion_sign(space, a, b, out, lo, h)
    for _ in range(48):
        if hi - lo <= 4.0 * h:
            break
        mid = 0.5 * (lo + hi)
        if _motion_sign(space, a, b, out, mid, h) == s_lo:
            lo = mid
        else:
            hi = mid
    return hi


def _step_signs(
    poses: FloatArray, ds: float, rho: float
) -> tuple[NDArray[np.int8], NDArray[np.bool_]]:
    """Per step: the sign of the motion and whether the step straddles a cusp.

    A step of arc length ``ds`` driven in one direction has a chord of at least
    ``2 rho sin(ds / 2 rho)``; a step that reverses inside is visibly shorter.
    """
    d = np.diff(poses[:, :2], axis=0)
    mid = poses[:-1, 2] + 0.5 * np.angle(np.exp(1j * np.diff(poses[:, 2])))
    along = d[:, 0] * np.cos(mid) + d[:, 1] * np.sin(mid)
    signs = np.where(along < 0.0, -1, 1).astype(np.int8)
    min_chord = 2.0 * rho * math.sin(min(ds / (2.0 * rho), math.pi / 2)) * (1.0 - 1e-9)
    return signs, np.hypot(d[:, 0], d[:, 1]) < min_chord


def reeds_shepp_path(
    q0: ArrayLike, q1: ArrayLike, rho: float, step: float
) -> tuple[FloatArray, NDArray[np.int8], float]:
    """The shortest Reeds-Shepp path sampled at uniform arc spacing <= ``step`` [m].

    OMPL does not expose the segments. Each step's direction is the sign of its displacement
    along the mid-step heading; a step whose chord is shorter than any one-direction motion
    of that arc length straddles a cusp, which is then located by bisection (to a few 1e-6 m)
    and inserted as an extra pose, so that no step of the result reverses inside. Two cusps
    closer than ``step`` would be merged (not seen at the radii used here).

    Returns:
        ``(poses (K, 3), directions (K,) int8, length [m])``: ``directions[k]`` is the driving
        direction (+1 forward, -1 reverse) from pose ``k`` to ``k + 1`` (the last repeats);
        poses include both ends, the last equals ``q1`` (yaw wrapped to [-pi, pi)).
    """
    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f"sampling step must be finite and > 0, got {step!r}")
    length = reeds_shepp_distance(q0, q1, rho)
    n = max(1, int(math.ceil(length / step - 1e-9)))
    ts = np.linspace(0.0, 1.0, n + 1)
    poses = reeds_shepp_interpolate(q0, q1, rho, ts)
    signs, mixed = _step_signs(poses, length / n, _check_rho(rho))
    if not mixed.any():
        return poses, np.append(signs, signs[-1]), length
    space, a, b, out = _space("rs", _check_rho(rho))
    h = 1e-6 / max(length, 1.0)  # forward-difference fraction: ~1e-6 m
    fracs, dirs = [], []
    for k in range(n):
        fracs.append(ts[k])
        if mixed[k]:
            dirs.append(_motion_sign(space, a, b, out, ts[k], h))
            fracs.append(_find_cusp(space, a, b, out, ts[k], ts[k + 1], h))
            dirs.append(_motion_sign(space, a, b, out, fracs[-1], h))
        else:
            dirs.append(int(signs[k]))
    fracs.append(1.0)
    dirs.append(dirs[-1])
    return _interpolate("rs", q0, q1, rho, np.asarray(fracs)), np.asarray(dirs, np.int8), length
