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

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.geometry.collision import CollisionWorld, Footprint
from planners.geometry.dubins import edges_free_trusted, first_free_trusted, is_long_path_trusted
from planners.relopush import _prereloc_kernel as PK
from planners.relopush.push_graph import EdgeBatch, EdgeMotion, PreRelocation, PushGraph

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
    _all: tuple[Candidates, IntArray, IntArray] | None = None
    _geo: FloatArray | None = None

    def box_candidates(self, graph: PushGraph, r: int) -> list[Candidates]:
        """Nearest-first candidates for pushes leaving each side of ``remaining[r]``.

        Candidate centres lie along the box's 4 push directions, ``prereloc_step`` apart, up
        to the walls, on rays the car can start (it stands ``standoff`` behind the box) and
        only as far as the straight push is clear; the 4 sides share them, each keeping
        those it can re-approach (the car stands behind the new centre) or that lie straight
        ahead. One kernel call (``_prereloc_kernel``) for all 4 sides.
        """
        n, geo = int(graph.remaining[r]), self._geometry()
        car = self.world.kernel_args(self.car_fp)
        push = self.world.kernel_args(self.push_fp)
        heads = np.ascontiguousarray(graph.vertices[4 * r: 4 * r + 4, 2])
        h, d, centre, q0, count = PK.box_candidates_kernel(
            np.ascontiguousarray(self.boxes[n]), heads, geo, car[:2], push[:2], car[2],
            self.world.skip_mask([n]), car[3])
        at = np.concatenate([[0], np.cumsum(count)])
        return [Candidates(h[at[k]:at[k + 1]], d[at[k]:at[k + 1]], centre[at[k]:at[k + 1]],
                           q0[at[k]:at[k + 1]]) for k in range(4)]

    def _geometry(self) -> FloatArray:
        """The kernels' ``geo`` array (offset, standoff, steps, box size, walls), made once."""
        if self._geo is None:
            cfg, ws = self.config, self.world.workspace
            self._geo = np.array([self.offset, cfg.standoff, cfg.sample_step,
                                  cfg.prereloc_step, self.box_size, cfg.wall_margin, ws.width,
                                  ws.height])
        return self._geo

    def _table(self, graph: PushGraph) -> tuple[Candidates, IntArray, IntArray]:
        """Every box vertex's candidates concatenated, with per-vertex start and count.

        One kernel call for all boxes (``boxes_candidates_kernel``): the rows of
        :meth:`box_candidates` for every box and side, in that order.
        """
        if self._all is None:
            car = self.world.kernel_args(self.car_fp)
            push = self.world.kernel_args(self.push_fp)
            heads = np.ascontiguousarray(graph.vertices[: 4 * graph.m, 2].reshape(-1, 4))
            h, d, centre, q0, count = PK.boxes_candidates_kernel(
                np.ascontiguousarray(self.boxes), np.ascontiguousarray(graph.remaining), heads,
                self._geometry(), car[:2], push[:2], car[2], car[3])
            start = (np.cumsum(count) - count).astype(np.int64)  # exclusive prefix sums
            self._all = (Candidates(h, d, centre, q0), start, count)
        return self._all

    def __call__(self, graph: PushGraph, batch: EdgeBatch, invalid: IntArray
                 ) -> dict[int, EdgeMotion]:
        """Repair the ``invalid`` edges of ``batch`` where a prerelocation makes them free."""
        edges = np.asarray(invalid, dtype=np.int64)
        cfg = self.config
        if not self.extended and len(edges):
            edges = edges[~is_long_path_trusted(batch.q0[edges], batch.q1[edges], cfg.r_push)]
        if len(edges):  # no candidate can help when the arrival pose itself is blocked
            q1 = batch.q1[edges]
            end_free, _ = edges_free_trusted(q1, q1, cfg.r_push, cfg.sample_step, self.world,
                                             self.push_fp, batch.ignore[edges])
            edges = edges[end_free]
        if len(edges) == 0:
            return {}
        table, start, count = self._table(graph)
        v = batch.src[edges]
        tries = cfg.max_prereloc_tries
        n = count[v] if tries == 0 else np.minimum(count[v], tries)
        best, length = first_free_trusted(start[v], n, table.q0, batch.q1[edges], cfg.r_push,
                                          cfg.sample_step, self.world, self.push_fp,
                                          batch.ignore[edges], need_long=not self.extended)
        # insertion order as the former rank-window search: window of the rank, then edge
        hit = np.nonzero(best >= 0)[0]
        window = _WINDOW_STARTS.searchsorted(best[hit] - start[v][hit], side="right")
        hit = hit[np.lexsort((edges[hit], window))]
        out: dict[int, EdgeMotion] = {}
        idx = best[hit]
        for e, i, d, h, dist in zip(edges[hit].tolist(), idx.tolist(), length[hit].tolist(),
                                    table.heading[idx].tolist(), table.distance[idx].tolist(),
                                    strict=True):
            pre = PreRelocation(h, dist, table.centre[i])
            out[e] = EdgeMotion(table.q0[i], batch.q1[e], d + dist, pre)
        return out
