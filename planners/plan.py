"""Plan values returned by every planner: segments, metrics and typed failures.

A :class:`Plan` is an ordered tuple of :class:`Segment` s that join exactly (the end pose of one
is the start pose of the next); every pose is the car's REAR AXLE ``(x [m], y [m], yaw [rad])``.
Planners never raise for expected failures: they return a :class:`PlanFailure` naming why.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class SegmentKind(enum.Enum):
    """What a segment does; pushing kinds move exactly one box."""

    APPROACH = "approach"
    PRERELOCATE = "prerelocate"
    CLEAR_BLOCKER = "clear_blocker"
    DELIVER = "deliver"


class FailureReason(enum.Enum):
    """Why a planner gave up on a scenario."""

    INVALID_SCENARIO = "invalid_scenario"
    NO_PUSH_EDGE = "no_push_edge"
    APPROACH_FAILED = "approach_failed"
    NO_SOLUTION = "no_solution"
    TIME_BUDGET_EXCEEDED = "time_budget_exceeded"


def _frozen(a: np.ndarray, dtype: type, cols: int | None) -> np.ndarray:
    out: np.ndarray = np.array(a, dtype=dtype, copy=True)
    if cols is not None and (out.ndim != 2 or out.shape[1] != cols):
        raise ValueError(f"expected shape (K, {cols}), got {out.shape}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class Segment:
    """One continuous motion of the car.

    Attributes:
        kind: What the segment does.
        box: Name of the box pushed, or for ``APPROACH`` the box about to be pushed.
        path: ``(K, 3)`` read-only rear-axle poses, K >= 1.
        direction: ``(K,)`` int8; ``direction[k]`` is +1 (forward) or -1 (reverse) on the step
            from pose ``k`` to ``k + 1`` (the last entry repeats the one before it).
        pushing: Whether the box ``box`` sits at the bumper for the whole segment.
        box_path: ``(K, 3)`` box centre poses while pushing, else ``None``.
    """

    kind: SegmentKind
    box: str | None
    path: FloatArray
    direction: NDArray[np.int8]
    pushing: bool
    box_path: FloatArray | None = None

    def __post_init__(self) -> None:
        path = _frozen(self.path, np.float64, 3)
        direction = _frozen(np.asarray(self.direction).reshape(-1), np.int8, None)
        if len(path) == 0 or direction.shape != (len(path),):
            raise ValueError(f"direction {direction.shape} must match path {path.shape}, K >= 1")
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "direction", direction)
        if self.box_path is not None:
            box_path = _frozen(self.box_path, np.float64, 3)
            if box_path.shape != path.shape:
                raise ValueError(f"box_path {box_path.shape} must match path {path.shape}")
            object.__setattr__(self, "box_path", box_path)
        if self.pushing and (self.box_path is None or self.box is None):
            raise ValueError("a pushing segment needs box and box_path")

    @classmethod
    def trusted(cls, kind: SegmentKind, box: str | None, path: FloatArray,
                direction: NDArray[np.int8], pushing: bool,
                box_path: FloatArray | None = None) -> Segment:
        """A segment from fresh arrays a planner built and hands over: no checks, no copies.

        For the planners' motion building (two segments per motion, where the checks and
        copies of the constructor were a tenth of a motion's Python time): ``path``
        ``(K, 3)`` float64, ``direction`` ``(K,)`` int8 and ``box_path`` must be valid as
        the constructor requires and held by nobody else; they are made read-only here.
        """
        seg = object.__new__(cls)
        for name, value in (("kind", kind), ("box", box), ("path", path),
                            ("direction", direction), ("pushing", pushing),
                            ("box_path", box_path)):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(seg, name, value)
        return seg

    @property
    def length(self) -> float:
        """Driven length [m]: the sum of the chord lengths between consecutive poses."""
        d = self.path[1:, :2] - self.path[:-1, :2]
        # np.linalg.norm(d, axis=1) is this sum of squares and root, without its overhead
        return float(np.sqrt(np.add.reduce(d * d, axis=1)).sum())


@dataclass(frozen=True, slots=True)
class PlanMetrics:
    """Table I/II metrics of one plan; lengths in metres, time in seconds."""

    success: bool
    planning_time_s: float
    total_length_m: float
    push_length_m: float
    n_prerelocations: int
    n_blocker_removals: int


@dataclass(frozen=True, slots=True)
class Plan:
    """A successful plan.

    Attributes:
        segments: The motions in execution order; consecutive segments join exactly.
        metrics: Lengths, counts and planning time.
        final_box_poses: ``(N, 3)`` box poses after the plan, in ``scenario.boxes`` order.
        delivery_order: Box names in the order they are delivered.
    """

    segments: tuple[Segment, ...]
    metrics: PlanMetrics
    final_box_poses: FloatArray
    delivery_order: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "final_box_poses", _frozen(self.final_box_poses, np.float64, 3))

    @property
    def success(self) -> bool:
        """Always True; lets callers branch on ``result.success`` for Plan | PlanFailure."""
        return True

    def robot_path(self) -> FloatArray:
        """All rear-axle poses of the plan concatenated, joints not repeated: ``(K, 3)``."""
        parts = [s.path if i == 0 else s.path[1:] for i, s in enumerate(self.segments)]
        return np.concatenate(parts, axis=0) if parts else np.zeros((0, 3))


@dataclass(frozen=True, slots=True)
class PlanFailure:
    """A typed planning failure: why, in words, and how long the attempt took [s]."""

    reason: FailureReason
    detail: str
    planning_time_s: float

    @property
    def success(self) -> bool:
        """Always False."""
        return False


def compute_metrics(
    segments: tuple[Segment, ...], planning_time_s: float
) -> PlanMetrics:
    """Metrics of a segment list: every driven metre counts, including approaches."""
    lengths = [s.length for s in segments]  # each once (the push sum reuses them)
    total = sum(lengths)
    push = sum(ln for ln, s in zip(lengths, segments, strict=True) if s.pushing)
    n_pre = sum(1 for s in segments if s.kind is SegmentKind.PRERELOCATE)
    n_blk = sum(1 for s in segments if s.kind is SegmentKind.CLEAR_BLOCKER)
    return PlanMetrics(True, planning_time_s, float(total), float(push), n_pre, n_blk)
