"""The push-traversability (PT) graph of one planning round and its shortest paths.

Vertices are box-centre pushing poses: 4 per remaining box and 4 per remaining box's
assigned goal (goals already filled get none). A directed edge u -> v means "push the box
from u to v": the rear axle follows the Dubins curve at ``r_push`` from the contact pose of
u to the contact pose of v, and the edge exists when the whole pushing footprint (car + box)
stays inside the walls and clear of every box but the pushed one and the target one.
Invalid edges may be repaired by a planner-specific callback (ReloPush: prerelocation; NPR:
a Hybrid A* push). All-pairs shortest paths come from one Floyd-Warshall pass (numba)
(at most 64 vertices), reused for every cost matrix.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from planners.geometry.collision import CollisionWorld, Footprint
from planners.geometry.dubins import edges_free, edges_free_trusted
from planners.relopush import _pose_kernels as PK
from planners.relopush.push_poses import axle_behind, vertex_poses
from planners.relopush.round_layout import edge_pairs, round_layout

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True, slots=True)
class PreRelocation:
    """A straight relocation push before an edge: heading [rad], distance [m], new centre."""

    heading: float
    distance: float
    centre: FloatArray


@dataclass(frozen=True, slots=True)
class EdgeMotion:
    """How an edge is driven: rear-axle ``q0 -> q1``, optionally after a prerelocation.

    ``path`` is an explicit rear-axle path (NPR's Hybrid A* push); ``None`` means the Dubins
    curve at ``r_push`` from ``q0`` to ``q1``. ``blockers`` are boxes (scenario indices) lying
    across the curve that must be pushed aside first (see :func:`through_blockers`).
    """

    q0: FloatArray
    q1: FloatArray
    length: float
    prereloc: PreRelocation | None = None
    path: FloatArray | None = None
    blockers: tuple[int, ...] = ()


@dataclass(frozen=True, slots=True)
class EdgeBatch:
    """The candidate edges of a round: vertex indices, rear-axle endpoints, ignore lists."""

    src: IntArray
    dst: IntArray
    q0: FloatArray
    q1: FloatArray
    ignore: IntArray


#: (graph, batch, indices of invalid edges) -> {edge index: EdgeMotion}
Repair = Callable[["PushGraph", EdgeBatch, IntArray], dict[int, EdgeMotion]]


def _filled(shape: tuple[int, ...], value: float | bool, dtype: type) -> np.ndarray:
    """``np.full(shape, value, dtype)`` (a third of its cost: no wrapper)."""
    out: np.ndarray = np.empty(shape, dtype=dtype)
    out.fill(value)
    return out


@dataclass
class PushGraph:
    """One round's PT graph over the remaining boxes ``remaining`` (scenario indices).

    Vertex ``4 r + k`` is side k of ``remaining[r]``; vertex ``4 m + 4 r + k`` is side k of
    its goal. ``owner[v]`` is the box (scenario index) a vertex belongs to.
    """

    remaining: IntArray
    vertices: FloatArray
    owner: IntArray
    is_goal: NDArray[np.bool_]
    offset: float
    weight: FloatArray = field(init=False)
    motions: dict[tuple[int, int], EdgeMotion] = field(default_factory=dict)
    dist: FloatArray = field(init=False)
    nxt: IntArray = field(init=False)
    approachable: NDArray[np.bool_] = field(init=False)

    _prereloc: NDArray[np.bool_] = field(init=False, repr=False)
    _costs: FloatArray | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        v = len(self.vertices)
        self.weight = _filled((v, v), np.inf, np.float64)  # np.full, without its wrapper
        self.approachable = _filled((v,), True, np.bool_)
        self._prereloc = np.zeros((v, v), dtype=bool)  # edge u -> v starts with a prereloc

    @property
    def m(self) -> int:
        """Number of remaining boxes."""
        return int(len(self.remaining))

    def box_vertex(self, r: int, k: int) -> int:
        """Vertex of side ``k`` of ``remaining[r]``."""
        return 4 * r + k

    def goal_vertex(self, r: int, k: int) -> int:
        """Vertex of side ``k`` of the goal of ``remaining[r]``."""
        return 4 * self.m + 4 * r + k

    def add(self, u: int, v: int, motion: EdgeMotion) -> None:
        """Add (or improve) edge ``u -> v``."""
        if motion.length < self.weight[u, v]:
            self.weight[u, v] = motion.length
            self.motions[(u, v)] = motion
            self._prereloc[u, v] = motion.prereloc is not None

    def solve(self) -> None:
        """All-pairs shortest paths (Floyd-Warshall, ``_pose_kernels.floyd_warshall``)."""
        self.dist, self.nxt = PK.floyd_warshall(self.weight)
        self._costs = None

    def _first_hop_weights(self, u: int) -> FloatArray:
        """Weights ``(V,)`` of the edges that can START a delivery from vertex ``u``, else inf.

        A plain first edge needs the car to stand ``standoff`` behind ``u``
        (``approachable``); a prerelocation edge starts elsewhere, its start was checked.
        """
        w = self.weight[u]
        if self.approachable[u]:
            return w
        return np.where(self._prereloc[u], w, np.inf)

    def cost_matrix(self, r: int) -> FloatArray:
        """``(4, 4)`` delivery costs from the sides of ``remaining[r]`` to its goal's sides."""
        return self.cost_matrices()[r]

    def cost_matrices(self) -> FloatArray:
        """``(m, 4, 4)``: :meth:`cost_matrix` of every box, computed once (rounds revisit).

        The same sums and minima as one box at a time, for all boxes in one kernel call.
        """
        if self._costs is None:
            self._costs = PK.cost_kernel(self.weight, self.dist, self.approachable,
                                         self._prereloc, self.m)
        return self._costs

    def delivery_path(self, r: int, i: int, j: int) -> list[int]:
        """Vertices of the cheapest delivery from side ``i`` of ``remaining[r]`` to side ``j``."""
        u, goal = self.box_vertex(r, i), self.goal_vertex(r, j)
        total = self._first_hop_weights(u) + self.dist[:, goal]
        k = int(np.argmin(total))
        return [u] + self.path(k, goal) if np.isfinite(total[k]) else []

    def path(self, u: int, v: int) -> list[int]:
        """Vertex sequence of the shortest path ``u -> v`` (empty when unreachable)."""
        if not np.isfinite(self.dist[u, v]):
            return []
        out = [u]
        while u != v:
            u = int(self.nxt[u, v])
            out.append(u)
        return out


def round_vertices(boxes: FloatArray, goal_sides: FloatArray, remaining: IntArray
                   ) -> tuple[FloatArray, IntArray, NDArray[np.bool_]]:
    """Vertices, owners and goal flags of a round (box sides first, then goal sides).

    The numpy reference of the planner's one-kernel round setup (:func:`_round`, tested equal).

    ``goal_sides`` are the ``(4 N, 3)`` arrival vertices of every box's goal (already fitted
    inside the walls, see :func:`planners.relopush.push_poses.fit_arrivals`). The owners and
    flags are shared read-only arrays (one per set of remaining boxes).
    """
    rows, owner, is_goal = round_layout(tuple(np.asarray(remaining).tolist()))
    verts = np.concatenate([vertex_poses(boxes[remaining]), goal_sides[rows]])
    return verts, owner, is_goal


def edge_batch(graph: PushGraph) -> EdgeBatch:
    """All candidate edges: every ordered pair of distinct boxes, every box -> every goal.

    The numpy reference of :func:`_round`'s edge batch (tested equal).

    Box -> goal edges are needed for every remaining goal, not only the box's own: a path
    ``Y -> X -> goal(Y)`` ends with an edge from a vertex of X. Goals already filled get no
    vertices (the original added them and checked edges into them: wasted work). Contact
    poses are computed once per vertex, then gathered per edge (the same values).
    """
    src, dst = edge_pairs(graph.m)
    ignore = np.empty((len(src), 2), dtype=np.int64)
    ignore[:, 0] = graph.owner[src]
    ignore[:, 1] = np.where(graph.is_goal[dst], -1, graph.owner[dst])
    contact = axle_behind(graph.vertices, graph.offset)
    return EdgeBatch(src, dst, contact[src], contact[dst], ignore)


def through_blockers(batch: EdgeBatch, edges: IntArray, boxes: IntArray, world: CollisionWorld,
                     footprint: Footprint, r_push: float, step: float, penalty: float
                     ) -> dict[int, EdgeMotion]:
    """Invalid ``edges`` that become free when ONE more box of ``boxes`` is moved away.

    An improvement beyond the paper (whose blockers are only boxes ON graph vertices): the
    box across the curve becomes a blocker of the edge, relocated before the delivery; the
    weight adds ``penalty`` [m] for that extra work. One batched kernel call per box.
    """
    out: dict[int, EdgeMotion] = {}
    edges = np.asarray(edges, dtype=np.int64)
    done = np.zeros(len(edges), dtype=bool)  # edges already in ``out``
    for k in boxes:
        sel = np.flatnonzero(~done & (batch.ignore[edges] != k).all(axis=1))
        todo = edges[sel]
        if len(todo) == 0:
            continue
        ign = np.column_stack([batch.ignore[todo], np.full(len(todo), k)])
        free, length = edges_free(batch.q0[todo], batch.q1[todo], r_push, step, world,
                                  footprint, ign)
        done[sel[free]] = True
        for e, ln in zip(todo[free], length[free], strict=True):
            out[int(e)] = EdgeMotion(batch.q0[e], batch.q1[e], float(ln) + penalty,
                                     blockers=(int(k),))
    return out


def _round(boxes: FloatArray, goal_sides: FloatArray, remaining: IntArray, offset: float,
           behind: float) -> tuple[PushGraph, EdgeBatch, FloatArray]:
    """The empty graph, the edge batch and the box sides' poses ``behind`` [m] behind them.

    :func:`round_vertices` and :func:`edge_batch` in one kernel call (the same values).
    """
    rem = np.ascontiguousarray(remaining, dtype=np.int64)
    _, owner, is_goal = round_layout(tuple(rem.tolist()))
    src, dst = edge_pairs(len(rem))
    verts, q0, q1, ignore, poses = PK.round_setup(
        np.ascontiguousarray(boxes, dtype=np.float64), np.ascontiguousarray(goal_sides), rem,
        src, dst, owner, is_goal, -offset, -behind)
    return PushGraph(remaining, verts, owner, is_goal, offset), EdgeBatch(
        src, dst, q0, q1, ignore), poses


def _add_free(graph: PushGraph, batch: EdgeBatch, free: NDArray[np.bool_],
              length: FloatArray) -> None:
    """Add the free edges of ``batch`` to a graph that has no edges yet.

    The batch's ``(src, dst)`` pairs are distinct, so this is :meth:`PushGraph.add` for
    each free edge of finite length, without the per-edge weight lookups.
    """
    ok = np.nonzero(free & (length < np.inf))[0]
    src, dst = batch.src[ok], batch.dst[ok]
    graph.weight[src, dst] = length[ok]
    q0, q1 = batch.q0[ok], batch.q1[ok]
    for k, (u, v, ln) in enumerate(zip(src.tolist(), dst.tolist(), length[ok].tolist(),
                                       strict=True)):
        graph.motions[(u, v)] = EdgeMotion(q0[k], q1[k], ln)


def build_graph(boxes: FloatArray, goal_sides: FloatArray, remaining: IntArray, offset: float,
                world: CollisionWorld, footprint: Footprint, r_push: float, step: float,
                repair: Repair | None = None,
                approach: tuple[Footprint, float] | None = None,
                through: float | None = None) -> PushGraph:
    """Build, check, repair and solve one round's PT graph.

    Args:
        boxes: ``(N, 3)`` current box poses (all boxes; the world holds them as obstacles).
        goal_sides: ``(4 N, 3)`` arrival vertices of each box's goal.
        remaining: Scenario indices of the boxes still to deliver.
        offset: Rear axle -> box centre while pushing [m].
        world: Walls and every box as obstacles (indices = scenario indices).
        footprint: Car + box pushing footprint.
        r_push: Push turning radius [m].
        step: Collision-check spacing [m].
        repair: Optional callback turning invalid edges into motions.
        approach: ``(car footprint, standoff)``: mark box vertices whose approach pose
            (``standoff`` behind contact) is blocked; they cannot start a plain delivery.
        through: If given, the penalty [m] of edges that are free once one more remaining
            box is moved away (:func:`through_blockers`).
    """
    graph, batch, behind = _round(boxes, goal_sides, remaining, offset,
                                  offset + (0.0 if approach is None else approach[1]))
    if approach is not None:  # goal vertices start no delivery
        graph.approachable = np.zeros(len(graph.vertices), dtype=bool)
        graph.approachable[: len(behind)] = world.trusted_poses_free(behind, approach[0])
    free, length = edges_free_trusted(batch.q0, batch.q1, r_push, step, world, footprint,
                                      batch.ignore)
    _add_free(graph, batch, free, length)
    if repair is not None:
        for k, motion in repair(graph, batch, np.flatnonzero(~free)).items():
            graph.add(int(batch.src[k]), int(batch.dst[k]), motion)
    if through is not None:
        invalid = np.flatnonzero(~free)  # those not repaired have no weight yet
        left = invalid[~np.isfinite(graph.weight[batch.src[invalid], batch.dst[invalid]])]
        for k, motion in through_blockers(batch, left, remaining, world, footprint, r_push,
                                          step, through).items():
            graph.add(int(batch.src[k]), int(batch.dst[k]), motion)
    graph.solve()
    return graph
