"""Kinematic replay of a plan: joins, curvature, footprint collisions, walls and goals.

This module is deliberately independent of the planners' numba collision kernels: it uses its
own vectorised numpy separating-axis test, so a planner bug in the shared geometry core cannot
hide from it. The benchmark counts a plan that fails validation as a failure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.plan import Plan, Segment
from planners.relopush.push_poses import box_ahead, contact_offset, delivered_mask
from relopush_gym.geometry import wrap_to_pi, yaw_error_mod
from relopush_gym.scenario import Scenario

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ValidationReport:
    """Outcome of :func:`validate_plan`: ``ok`` iff ``problems`` is empty."""

    ok: bool
    problems: tuple[str, ...]
    final_box_poses: FloatArray


@dataclass(frozen=True, slots=True)
class ReplayTolerances:
    """Numerical slack of the replay: joins [m], overlaps [m], curvature (relative), lateral [m]."""

    joint: float = 1e-6
    overlap: float = 1e-6
    curvature: float = 1e-6
    lateral: float = 1e-4


def _corners(centres: FloatArray, yaw: FloatArray, half: tuple[float, float]) -> FloatArray:
    """``(N, 4, 2)`` corners of rectangles with half extents ``half`` [m] along their axes."""
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    lx = np.array([1.0, -1.0, -1.0, 1.0]) * half[0]
    ly = np.array([1.0, 1.0, -1.0, -1.0]) * half[1]
    return np.stack([centres[:, :1] + c * lx - s * ly, centres[:, 1:2] + s * lx + c * ly], -1)


def _axes(yaw: FloatArray) -> FloatArray:
    """``(N, 2, 2)`` unit axes (body x, body y) of rectangles with yaw ``yaw``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], 1)


def _sat_depth(ca: FloatArray, ya: FloatArray, cb: FloatArray, yb: FloatArray) -> FloatArray:
    """Separating-axis overlap [m] of K rectangles (corners ``ca``) with M (``cb``): ``(K, M)``.

    Positive values are penetration depths along the best axis; <= 0 means apart or touching.
    """
    k, m = len(ca), len(cb)
    axes = np.concatenate([np.broadcast_to(_axes(ya)[:, None], (k, m, 2, 2)),
                           np.broadcast_to(_axes(yb)[None], (k, m, 2, 2))], axis=2)
    pa = np.einsum("kcd,kmad->kmac", ca, axes)
    pb = np.einsum("mcd,kmad->kmac", cb, axes)
    overlap = np.minimum(pa.max(-1), pb.max(-1)) - np.maximum(pa.min(-1), pb.min(-1))
    return np.asarray(overlap.min(-1))


def _rects(path: FloatArray, scenario: Scenario, pushing: bool) -> list[tuple[FloatArray, tuple]]:
    """Body rectangles (centres (K, 2), half extents) of the footprint along ``path``."""
    car = scenario.car
    c, s = np.cos(path[:, 2]), np.sin(path[:, 2])
    out = []
    mid, half = (car.front - car.back) / 2.0, (car.front + car.back) / 2.0
    out.append((path[:, :2] + mid * np.stack([c, s], -1), (half, car.half_width)))
    if pushing:
        off, h = contact_offset(car, scenario.box_spec), scenario.box_spec.size / 2.0
        out.append((path[:, :2] + off * np.stack([c, s], -1), (h, h)))
    return out


def _footprint_problems(path: FloatArray, others: FloatArray, scenario: Scenario,
                        pushing: bool, tol: ReplayTolerances) -> list[str]:
    ws, h = scenario.workspace, scenario.box_spec.size / 2.0
    out = []
    for centres, (hx, hy) in _rects(path, scenario, pushing):
        yaw = path[:, 2]
        ex = np.abs(np.cos(yaw)) * hx + np.abs(np.sin(yaw)) * hy
        ey = np.abs(np.sin(yaw)) * hx + np.abs(np.cos(yaw)) * hy
        over = np.maximum.reduce([ex - centres[:, 0], centres[:, 0] + ex - ws.width,
                                  ey - centres[:, 1], centres[:, 1] + ey - ws.height])
        bad = np.flatnonzero(over > tol.overlap)
        if len(bad):
            out.append(f"pose {bad[0]} crosses a wall by {over[bad[0]]:.4f} m")
        if len(others):
            depth = _sat_depth(_corners(centres, yaw, (hx, hy)), yaw,
                               _corners(others[:, :2], others[:, 2], (h, h)), others[:, 2])
            hit = np.argwhere(depth > tol.overlap)
            if len(hit):
                k, m = hit[0]
                out.append(f"pose {k} overlaps box #{m} by {depth[k, m]:.4f} m")
    return out


def _kinematic_problems(seg: Segment, radius: float, tol: ReplayTolerances) -> list[str]:
    p = seg.path
    if len(p) < 2:
        return []
    dxy = np.diff(p[:, :2], axis=0)
    chord = np.hypot(dxy[:, 0], dxy[:, 1])
    dyaw = wrap_to_pi(np.diff(p[:, 2]))
    out = []
    moving = chord > 1e-9
    if np.any(~moving & (np.abs(dyaw) > 1e-9)):
        out.append("turns on the spot")
    kappa = 2.0 * np.sin(np.abs(dyaw[moving]) / 2.0) / chord[moving]
    if len(kappa) and kappa.max() > (1.0 + tol.curvature) / radius:
        out.append(f"curvature {kappa.max():.4f} 1/m exceeds 1/{radius:.4f}")
    mean_yaw = p[:-1, 2] + dyaw / 2.0
    along = dxy[:, 0] * np.cos(mean_yaw) + dxy[:, 1] * np.sin(mean_yaw)
    lateral = -dxy[:, 0] * np.sin(mean_yaw) + dxy[:, 1] * np.cos(mean_yaw)
    # a curve with curvature <= 1/r deviates at most chord^2 / (2 r) from any tangent
    # direction between its ends (S-shaped chords included); more is a sideways jump
    if np.any(np.abs(lateral) > tol.lateral + chord**2 / (2.0 * radius)):
        out.append(f"moves sideways by {np.abs(lateral).max():.4f} m")
    sign = seg.direction[:-1].astype(np.float64)
    if np.any(moving & (along * sign < -1e-9)):
        out.append("driving direction disagrees with the motion")
    return out


def _push_problems(seg: Segment, box: FloatArray, scenario: Scenario,
                   tol: ReplayTolerances) -> list[str]:
    assert seg.box_path is not None
    bp = seg.box_path
    out = []
    if np.hypot(*(bp[0, :2] - box[:2])) > tol.joint or yaw_error_mod(bp[0, 2], box[2]) > 1e-6:
        out.append(f"push starts with the box at {bp[0]} but it is at {box}")
    rigid = box_ahead(seg.path, contact_offset(scenario.car, scenario.box_spec))
    if np.abs(rigid[:, :2] - bp[:, :2]).max() > tol.joint or np.abs(
            wrap_to_pi(rigid[:, 2] - bp[:, 2])).max() > 1e-6:
        out.append("box does not move rigidly with the bumper")
    return out


def _segment_problems(seg: Segment, boxes: FloatArray, idx: dict[str, int],
                      scenario: Scenario, config: PlannerConfig,
                      tol: ReplayTolerances) -> list[str]:
    radius = config.r_push if seg.pushing else config.r_free
    out = _kinematic_problems(seg, radius, tol)
    others = boxes
    if seg.pushing:
        if seg.box not in idx:
            return out + [f"pushes unknown box {seg.box!r}"]
        b = idx[seg.box]
        out += _push_problems(seg, boxes[b], scenario, tol)
        others = np.delete(boxes, b, axis=0)
    out += _footprint_problems(seg.path, others, scenario, seg.pushing, tol)
    return out


def _joint_problem(prev: FloatArray, start: FloatArray, tol: ReplayTolerances) -> str | None:
    gap = float(np.hypot(*(start[:2] - prev[:2])))
    turn = abs(float(wrap_to_pi(start[2] - prev[2])))
    if gap > tol.joint or turn > 1e-6:
        return f"jump of {gap:.4f} m / {turn:.4f} rad from the previous pose"
    return None


def validate_plan(scenario: Scenario, plan: Plan, config: PlannerConfig | None = None,
                  tolerances: ReplayTolerances | None = None) -> ValidationReport:
    """Replay ``plan`` from ``scenario`` and list every violation found.

    Checks: segments join (and the first starts at the robot), curvature <= 1/r_push while
    pushing and <= 1/r_free otherwise, no sideways motion, the footprint (car, or car + box
    while pushing) inside the walls and clear of every other box at its current pose, pushed
    boxes at the bumper and moving rigidly with it, every box at its goal within the env's
    tolerances, and ``plan.final_box_poses`` equal to the replayed poses.
    """
    cfg, tol = config or PlannerConfig(), tolerances or ReplayTolerances()
    boxes = scenario.box_poses().astype(np.float64).copy()
    idx = {b.name: i for i, b in enumerate(scenario.boxes)}
    prev = np.asarray(scenario.robot, dtype=np.float64)
    problems: list[str] = []
    for i, seg in enumerate(plan.segments):
        where = f"segment {i} ({seg.kind.value}, {seg.box})"
        joint = _joint_problem(prev, seg.path[0], tol)
        found = ([joint] if joint else []) + _segment_problems(seg, boxes, idx, scenario, cfg, tol)
        problems += [f"{where}: {p}" for p in found]
        if seg.pushing and seg.box in idx and seg.box_path is not None:
            boxes[idx[seg.box]] = seg.box_path[-1]
        prev = seg.path[-1]
    at_goal = delivered_mask(boxes, scenario.goal_poses(), cfg.goal_tolerance, cfg.yaw_tolerance)
    problems += [f"box {scenario.boxes[i].name} ends off its goal at {np.round(boxes[i], 3)}"
                 for i in np.flatnonzero(~at_goal)]
    final = np.asarray(plan.final_box_poses)
    if final.shape != boxes.shape or np.abs(final[:, :2] - boxes[:, :2]).max() > tol.joint:
        problems.append("final_box_poses disagree with the replay")
    return ValidationReport(not problems, tuple(problems), boxes)
