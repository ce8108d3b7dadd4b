"""Robot footprints (unions of rectangles in the rear-axle frame) and pose-array checks.

Split from :mod:`planners.geometry.collision`, which re-exports both names; the kernels'
footprint arrays are shared by every world with the same obstacle half-size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from relopush_gym.specs import BoxSpec, CarSpec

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


def footprint_args(footprint: Footprint, half: float) -> tuple[FloatArray, FloatArray]:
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
