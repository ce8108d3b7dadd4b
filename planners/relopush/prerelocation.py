"""Prerelocation (FindPreRelo): repair an invalid push edge by first moving its box straight.

For an invalid edge from side ``i`` of box ``n`` (heading ``psi_i``) to a target pose, the
candidates are box centres along the box's 4 push directions, ``step`` apart, nearest first
(``relopush_reference.md`` section 6). A candidate is kept when the straight relocation push to
it is collision free (full car + box footprint: real checks, not the reference's reflected
point test), the car can stand ``standoff`` behind it to push along ``psi_i``, and (paper mode)
the new edge is a Long path. The first candidate whose new Dubins edge is free wins; the edge
weight is the relocation distance plus the new Dubins length.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.geometry.collision import CollisionWorld, Footprint
from planners.geometry.dubins import edges_free, first_free, is_long_path
from planners.relopush.push_graph import EdgeBatch, EdgeMotion, PreRelocation, PushGraph
from planners.relopush.push_poses import axle_behind, straight_poses

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: candidate ranks where the graph's tie order changes (kept from the windowed search)
_WINDOW_STARTS = np.array([2, 8, 32])



@dataclass(frozen=True, slots=True)
class Candidates:
    """Prerelocation candidates of one source vertex, nearest first."""

    heading: FloatArray
    distance: FloatArray
    centre: FloatArray
    q0: FloatArray


@dataclass
class PreRelocator:
    """The ReloPush repair callback for :func:`planners.relopush.push_graph.build_graph`.

    ``extended=False`` is the paper's rule (only Short edges, candidates must give Long
    paths); ``extended=True`` (an improvement, used only when the paper's graph leads to a
    dead end) repairs every invalid edge with any free candidate.
    """

    boxes: FloatArray
    world: CollisionWorld
    car_fp: Footprint
    push_fp: Footprint
    config: PlannerConfig
    offset: float
    box_size: float
    extended: bool = False
    _ray_cache: dict[int, list[FloatArray]] = field(default_factory=dict)
    _all: tuple[Candidates, IntArray, IntArray] | None = None

    def _reach(self, n: int, heading: float) -> FloatArray:
        """Candidate distances [m] of box ``n`` along ``heading`` that keep it inside."""
        cfg, ws = self.config, self.world.workspace
        p = self.boxes[n]
        u = np.array([np.cos(heading), np.sin(heading)])
        half = self.box_size / 2.0 * (abs(np.cos(p[2])) + abs(np.sin(p[2]))) + cfg.wall_margin
        with np.errstate(divide="ignore"):
            lim = [((ws.width - half - p[0]) if u[0] > 0 else (p[0] - half)) / abs(u[0]),
                   ((ws.height - half - p[1]) if u[1] > 0 else (p[1] - half)) / abs(u[1])]
        reach = min(v for v in lim if np.isfinite(v))
        steps = np.arange(1, int(np.floor(reach / cfg.prereloc_step + 1e-9)) + 1)
        return np.asarray(steps * cfg.prereloc_step, dtype=np.float64)

    def _rays(self, n: int, headings: FloatArray) -> list[FloatArray]:
        """Free relocation distances [m] of box ``n`` along each heading (straight pushes).

        A distance is free when the car can stand behind the box to start the push and the
        whole straight push up to it is clear; all 4 rays are checked in one kernel call.
        """
        if n in self._ray_cache:
            return self._ray_cache[n]
        cfg = self.config
        dists = [self._reach(n, float(h)) for h in headings]
        starts = axle_behind(np.column_stack([np.repeat(self.boxes[n:n + 1, :2], 4, axis=0),
                                              headings]), self.offset)
        stand = self.world.poses_free(axle_behind(starts, cfg.standoff), self.car_fp,
                                      ignore=[n])
        lines = [straight_poses(s0, float(d[-1]) if len(d) else 0.0, cfg.sample_step)
                 for s0, d in zip(starts, dists, strict=True)]
        free = self.world.poses_free(np.vstack(lines), self.push_fp, ignore=[n])
        out, at = [], 0
        for k, (line, d) in enumerate(zip(lines, dists, strict=True)):
            ok = free[at:at + len(line)]
            at += len(line)
            if not stand[k] or len(d) == 0:
                out.append(np.zeros(0))
                continue
            bad = np.flatnonzero(~ok)
            if len(bad) == 0:
                out.append(d)
                continue
            free_len = float(np.hypot(*(line[max(bad[0] - 1, 0), :2] - line[0, :2])))
            out.append(np.asarray(d[d <= free_len + 1e-9], dtype=np.float64))
        self._ray_cache[n] = out
        return out

    def box_candidates(self, graph: PushGraph, r: int) -> list[Candidates]:
        """Nearest-first candidates for pushes leaving each side of ``remaining[r]``.

        The 4 sides share the rays and candidate centres; only the final heading, hence the
        contact pose and the re-approach check, differs (one batched check for all 4).
        """
        n = int(graph.remaining[r])
        heads = graph.vertices[4 * r: 4 * r + 4, 2]
        parts = [np.column_stack([np.full(len(d), h), d])
                 for h, d in zip(heads, self._rays(n, heads), strict=True)]
        hd = np.vstack(parts)
        hd = hd[np.argsort(hd[:, 1], kind="stable")]
        centre = self.boxes[n, :2][None] + hd[:, 1:2] * np.column_stack(
            [np.cos(hd[:, 0]), np.sin(hd[:, 0])])
        c = len(hd)
        q0 = axle_behind(np.column_stack([np.tile(centre, (4, 1)), np.repeat(heads, c)]),
                         self.offset)
        stand = self.world.poses_free(axle_behind(q0, self.config.standoff), self.car_fp,
                                      ignore=[n]).reshape(4, c)
        along = np.cos(hd[None, :, 0] - heads[:, None]) > 1.0 - 1e-9
        ok = stand | along
        q0 = q0.reshape(4, c, 3)
        return [Candidates(hd[ok[k], 0], hd[ok[k], 1], centre[ok[k]], q0[k][ok[k]])
                for k in range(4)]

    def _table(self, graph: PushGraph) -> tuple[Candidates, IntArray, IntArray]:
        """Every box vertex's candidates concatenated, with per-vertex start and count."""
        if self._all is None:
            parts = [c for r in range(graph.m) for c in self.box_candidates(graph, r)]
            count = np.array([len(c.distance) for c in parts], dtype=np.int64)
            start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
            table = Candidates(np.concatenate([c.heading for c in parts]),
                               np.concatenate([c.distance for c in parts]),
                               np.vstack([c.centre.reshape(-1, 2) for c in parts]),
                               np.vstack([c.q0.reshape(-1, 3) for c in parts]))
            self._all = (table, start, count)
        return self._all

    def __call__(self, graph: PushGraph, batch: EdgeBatch, invalid: IntArray
                 ) -> dict[int, EdgeMotion]:
        """Repair the ``invalid`` edges of ``batch`` where a prerelocation makes them free."""
        edges = np.asarray(invalid, dtype=np.int64)
        if not self.extended and len(edges):
            edges = edges[~is_long_path(batch.q0[edges], batch.q1[edges], self.config.r_push)]
        if len(edges):  # no candidate can help when the arrival pose itself is blocked
            q1 = batch.q1[edges]
            end_free, _ = edges_free(q1, q1, self.config.r_push, self.config.sample_step,
                                     self.world, self.push_fp, batch.ignore[edges])
            edges = edges[end_free]
        if len(edges) == 0:
            return {}
        table, start, count = self._table(graph)
        v = batch.src[edges]
        tries = self.config.max_prereloc_tries
        n = count[v] if tries == 0 else np.minimum(count[v], tries)
        best, length = first_free(start[v], n, table.q0, batch.q1[edges], self.config.r_push,
                                  self.config.sample_step, self.world, self.push_fp,
                                  batch.ignore[edges], need_long=not self.extended)
        # insertion order as the former rank-window search: window of the rank, then edge
        hit = np.flatnonzero(best >= 0)
        window = np.searchsorted(_WINDOW_STARTS, best[hit] - start[v][hit], side="right")
        hit = hit[np.lexsort((edges[hit], window))]
        out: dict[int, EdgeMotion] = {}
        for e, i, d in zip(edges[hit], best[hit], length[hit], strict=True):
            pre = PreRelocation(float(table.heading[i]), float(table.distance[i]),
                                table.centre[i])
            out[int(e)] = EdgeMotion(table.q0[i], batch.q1[e], float(d + table.distance[i]),
                                     pre)
        return out
