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

from planners.collision import CollisionWorld, Footprint
from planners.config import PlannerConfig
from planners.dubins import edges_free, is_long_path
from planners.push_graph import EdgeBatch, EdgeMotion, PreRelocation, PushGraph
from planners.push_poses import axle_behind, straight_poses

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: rank windows of the nearest-first search; each window is one batched kernel call
_WINDOWS = ((0, 2), (2, 8), (8, 32), (32, 10**9))


@dataclass(frozen=True, slots=True)
class Candidates:
    """Prerelocation candidates of one source vertex, nearest first."""

    heading: FloatArray
    distance: FloatArray
    centre: FloatArray
    q0: FloatArray


@dataclass
class PreRelocator:
    """The ReloPush repair callback for :func:`planners.push_graph.build_graph`.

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
    _cache: dict[int, Candidates] = field(default_factory=dict)
    _rays: dict[tuple[int, float], FloatArray] = field(default_factory=dict)
    _all: tuple[Candidates, IntArray, IntArray] | None = None

    def _ray(self, n: int, heading: float) -> FloatArray:
        """Free relocation distances [m] of box ``n`` along ``heading`` (cached per round)."""
        key = (n, heading)
        if key not in self._rays:
            self._rays[key] = self._free_ray(n, heading)
        return self._rays[key]

    def _free_ray(self, n: int, heading: float) -> FloatArray:
        """Free relocation distances [m] of box ``n`` along ``heading`` (straight push)."""
        cfg, ws = self.config, self.world.workspace
        p = self.boxes[n]
        u = np.array([np.cos(heading), np.sin(heading)])
        half = self.box_size / 2.0 * (abs(np.cos(p[2])) + abs(np.sin(p[2]))) + cfg.wall_margin
        with np.errstate(divide="ignore"):
            lim = [((ws.width - half - p[0]) if u[0] > 0 else (p[0] - half)) / abs(u[0]),
                   ((ws.height - half - p[1]) if u[1] > 0 else (p[1] - half)) / abs(u[1])]
        reach = min(v for v in lim if np.isfinite(v))
        steps = np.arange(1, int(np.floor(reach / cfg.prereloc_step + 1e-9)) + 1)
        if len(steps) == 0:
            return np.zeros(0)
        start = axle_behind(np.array([p[0], p[1], heading]), self.offset)[0]
        stand = axle_behind(start, cfg.standoff)
        if not self.world.path_free(stand, self.car_fp, ignore=[n]):
            return np.zeros(0)
        dists = steps * cfg.prereloc_step
        line = straight_poses(start, float(dists[-1]), cfg.sample_step)
        hit = self.world.first_collision(line, self.push_fp, ignore=[n])
        if hit < 0:
            return np.asarray(dists, dtype=np.float64)
        free_len = float(np.hypot(*(line[max(hit - 1, 0), :2] - start[:2])))
        return np.asarray(dists[dists <= free_len + 1e-9], dtype=np.float64)

    def candidates(self, graph: PushGraph, vertex: int) -> Candidates:
        """Nearest-first candidates for pushes leaving ``vertex`` (cached per round)."""
        if vertex in self._cache:
            return self._cache[vertex]
        n, r = int(graph.owner[vertex]), vertex // 4
        psi = float(graph.vertices[vertex, 2])
        parts = []
        for k in range(4):
            h = float(graph.vertices[4 * r + k, 2])
            d = self._ray(n, h)
            parts.append(np.column_stack([np.full(len(d), h), d]))
        hd = np.vstack(parts)
        hd = hd[np.argsort(hd[:, 1], kind="stable")]
        centre = self.boxes[n, :2][None] + hd[:, 1:2] * np.column_stack(
            [np.cos(hd[:, 0]), np.sin(hd[:, 0])])
        q0 = axle_behind(np.column_stack([centre, np.full(len(hd), psi)]), self.offset)
        ok = self.world.poses_free(axle_behind(q0, self.config.standoff), self.car_fp,
                                   ignore=[n]) | (np.cos(hd[:, 0] - psi) > 1.0 - 1e-9)
        c = Candidates(hd[ok, 0], hd[ok, 1], centre[ok], q0[ok])
        self._cache[vertex] = c
        return c

    def _table(self, graph: PushGraph) -> tuple[Candidates, IntArray, IntArray]:
        """Every box vertex's candidates concatenated, with per-vertex start and count."""
        if self._all is None:
            parts = [self.candidates(graph, v) for v in range(4 * graph.m)]
            count = np.array([len(c.distance) for c in parts], dtype=np.int64)
            start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
            table = Candidates(np.concatenate([c.heading for c in parts]),
                               np.concatenate([c.distance for c in parts]),
                               np.vstack([c.centre.reshape(-1, 2) for c in parts]),
                               np.vstack([c.q0.reshape(-1, 3) for c in parts]))
            self._all = (table, start, count)
        return self._all

    def _rows(self, graph: PushGraph, batch: EdgeBatch, edges: IntArray, lo: int, hi: int
              ) -> tuple[IntArray, IntArray]:
        """(edge, global candidate index) rows of one rank window, edge-major, nearest first."""
        _, start, count = self._table(graph)
        v = batch.src[edges]
        n = np.clip(count[v] - lo, 0, hi - lo)
        ee = np.repeat(edges, n)
        rank = lo + np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        return ee, np.repeat(start[v], n) + rank

    def _window(self, graph: PushGraph, batch: EdgeBatch, edges: IntArray, lo: int, hi: int
                ) -> dict[int, EdgeMotion]:
        table = self._table(graph)[0]
        ee, ci = self._rows(graph, batch, edges, lo, hi)
        if not self.extended and len(ee):
            keep = is_long_path(table.q0[ci], batch.q1[ee], self.config.r_push)
            ee, ci = ee[keep], ci[keep]
        if len(ee) == 0:
            return {}
        free, length = edges_free(table.q0[ci], batch.q1[ee], self.config.r_push,
                                  self.config.sample_step, self.world, self.push_fp,
                                  batch.ignore[ee])
        hit = np.flatnonzero(free)
        _, first = np.unique(ee[hit], return_index=True)
        out: dict[int, EdgeMotion] = {}
        for row in hit[first]:
            e, i = int(ee[row]), int(ci[row])
            pre = PreRelocation(float(table.heading[i]), float(table.distance[i]),
                                table.centre[i])
            out[e] = EdgeMotion(table.q0[i], batch.q1[e],
                                float(length[row] + table.distance[i]), pre)
        return out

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
        out: dict[int, EdgeMotion] = {}
        tries = self.config.max_prereloc_tries
        cap = 10**9 if tries == 0 else tries
        for lo, hi in _WINDOWS:
            todo = edges[~np.isin(edges, np.fromiter(out, dtype=np.int64, count=len(out)))]
            if len(todo) == 0 or lo >= cap:
                break
            out.update(self._window(graph, batch, todo, lo, min(hi, cap)))
        return out
