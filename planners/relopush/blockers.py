"""Blocking-object removal: where to push a box that sits on a delivery's graph path.

A Dijkstra path may run through vertices of other boxes (``relopush_reference.md`` section 7):
those boxes are in the way and are pushed straight aside first. The target search steps along
each of the blocker's 4 push directions and keeps, per direction, the first centre that is
``clearance`` away from every other box and from the delivery corridor and whose square stays
inside the walls. Candidates come back nearest first; the caller then checks the real push and
approach (the reference skipped those checks) and falls back to the next candidate.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from planners.relopush.push_graph import PushGraph
from relopush_gym.specs import Workspace

FloatArray = NDArray[np.float64]


def path_blockers(graph: PushGraph, vertices: list[int]) -> list[int]:
    """Boxes to move before a delivery along ``vertices``, first seen first.

    The owners of intermediate vertices (the paper's rule) and the boxes the edges were
    allowed to pass through (``EdgeMotion.blockers``).
    """
    src = int(graph.owner[vertices[0]])
    out: list[int] = []
    for k, v in enumerate(vertices[1:], start=1):
        motion = graph.motions[(vertices[k - 1], v)]
        owners = [int(graph.owner[v])] if k < len(vertices) - 1 else []
        for b in [*motion.blockers, *owners]:
            if b != src and b not in out:
                out.append(b)
    return out


def blocker_targets(
    boxes: FloatArray, blocker: int, corridor: FloatArray, workspace: Workspace,
    box_size: float, clearance: float, step: float, wall_margin: float = 0.0,
    spread: float = 0.4,
) -> list[tuple[float, float]]:
    """Candidate straight relocations ``(heading [rad], distance [m])`` of ``blocker``.

    Args:
        boxes: ``(N, 3)`` current box poses (relocated blockers already moved).
        blocker: Index of the box to move.
        corridor: ``(P, 2)`` points the delivery sweeps (box centres and rear-axle points).
        workspace: The walls.
        box_size: Cube side [m].
        clearance: Minimum distance [m] of the new centre from other centres and the corridor.
        step: Search step along each direction [m].
        wall_margin: Extra distance the square keeps from the walls [m].
        spread: A second candidate per direction is the first clear point at least this much
            [m] beyond the first (an alternative for retries; the reference kept one).

    Returns:
        At most two candidates per push direction, sorted by distance.
    """
    p = boxes[blocker]
    half = box_size / 2.0 * (abs(np.cos(p[2])) + abs(np.sin(p[2]))) + wall_margin
    others = np.vstack([np.delete(boxes, blocker, axis=0)[:, :2], corridor.reshape(-1, 2)])
    reach = np.hypot(workspace.width, workspace.height)
    s = np.arange(1, int(reach / step) + 1) * step
    out = []
    for k in range(4):
        h = float(p[2] + k * np.pi / 2.0)
        pts = p[None, :2] + s[:, None] * np.array([np.cos(h), np.sin(h)])[None]
        inside = ((pts[:, 0] >= half) & (pts[:, 0] <= workspace.width - half)
                  & (pts[:, 1] >= half) & (pts[:, 1] <= workspace.height - half))
        n_in = int(np.argmin(inside)) if not inside.all() else len(inside)
        if n_in == 0:
            continue
        gap = np.hypot(pts[:n_in, None, 0] - others[None, :, 0],
                       pts[:n_in, None, 1] - others[None, :, 1]).min(axis=1)
        ok = np.flatnonzero(gap >= clearance)
        if len(ok):
            out.append((h, float(s[ok[0]])))
            far = ok[s[ok] >= s[ok[0]] + spread - 1e-9]
            if len(far):
                out.append((h, float(s[far[0]])))
    return sorted(out, key=lambda c: c[1])
