"""PT graph: edge enumeration, shortest paths, and that every free edge really is free."""

from __future__ import annotations

import numpy as np

from planners.config import PlannerConfig
from planners.geometry import dubins
from planners.geometry.collision import CollisionWorld, Footprint
from planners.relopush.push_graph import (
    PushGraph,
    _round,
    build_graph,
    edge_batch,
    round_vertices,
)
from planners.relopush.push_poses import axle_behind, vertex_poses
from planners.validate import ValidationRules, fill_in
from planners.validate.replay import _geometry
from relopush_gym.specs import contact_offset
from relopush_gym.tasks.instances import load_scenarios


def _graph(rng: np.random.Generator, m: int) -> PushGraph:
    boxes = np.column_stack([rng.uniform(0, 4, m), rng.uniform(0, 5, m), np.zeros(m)])
    verts, owner, is_goal = round_vertices(boxes, vertex_poses(boxes), np.arange(m))
    return PushGraph(np.arange(m), verts, owner, is_goal, 0.375)


def test_edge_batch_counts_match_the_reference(rng: np.random.Generator) -> None:
    for m in (1, 3, 8):
        batch = edge_batch(_graph(rng, m))
        assert len(batch.src) == 16 * m * (2 * m - 1)
        g = _graph(rng, m)
        assert not np.any(g.is_goal[batch.src])
        same = g.owner[batch.src] == g.owner[batch.dst]
        assert not np.any(same & ~g.is_goal[batch.dst])


def test_the_round_kernel_equals_the_numpy_reference(rng: np.random.Generator) -> None:
    for n, rem in ((3, [0, 1, 2]), (8, [1, 4, 5, 7]), (2, [1])):
        boxes = np.column_stack([rng.uniform(0, 4, n), rng.uniform(0, 5, n),
                                 rng.uniform(-np.pi, np.pi, n)])
        goals = vertex_poses(np.column_stack([rng.uniform(0, 4, n), rng.uniform(0, 5, n),
                                              np.zeros(n)]))
        remaining = np.array(rem, dtype=np.int64)
        graph, batch, behind = _round(boxes, goals, remaining, 0.375, 0.5)
        verts, owner, is_goal = round_vertices(boxes, goals, remaining)
        ref = edge_batch(PushGraph(remaining, verts, owner, is_goal, 0.375))
        np.testing.assert_array_equal(graph.vertices, verts)
        np.testing.assert_array_equal(graph.owner, owner)
        np.testing.assert_array_equal(graph.is_goal, is_goal)
        for name in ("src", "dst", "q0", "q1", "ignore"):
            np.testing.assert_array_equal(getattr(batch, name), getattr(ref, name))
        np.testing.assert_array_equal(behind, axle_behind(verts[: 4 * len(rem)], 0.5))


def test_floyd_warshall_matches_bellman_ford(rng: np.random.Generator) -> None:
    g = _graph(rng, 3)
    n = len(g.vertices)
    w = np.where(rng.random((n, n)) < 0.15, rng.uniform(0.5, 3.0, (n, n)), np.inf)
    g.weight = w
    g.solve()
    for s in range(0, n, 5):
        d = np.full(n, np.inf)
        d[s] = 0.0
        for _ in range(n):
            d = np.minimum(d, (d[:, None] + w).min(axis=0))
        np.testing.assert_allclose(g.dist[s], d)
        for t in np.flatnonzero(np.isfinite(d)):
            path = g.path(s, int(t))
            assert path[0] == s and path[-1] == t
            assert np.isclose(sum(w[a, b] for a, b in zip(path[:-1], path[1:], strict=True))
                              if len(path) > 1
                              else 0.0, d[t])


def test_free_edges_are_free_by_independent_replay() -> None:
    sc = load_scenarios("m5", (4.0, 5.2))[0]
    cfg = PlannerConfig()
    boxes, off = sc.box_poses(), contact_offset(sc.car, sc.box_spec)
    world = CollisionWorld(sc.workspace, boxes, sc.box_spec.size)
    fp = Footprint.pushing(sc.car, sc.box_spec)
    g = build_graph(boxes, vertex_poses(sc.goal_poses()), np.arange(len(boxes)), off, world, fp,
                    cfg.r_push, cfg.sample_step)
    assert g.motions
    for (u, v), mo in g.motions.items():
        path = dubins.path(mo.q0, mo.q1, cfg.r_push, cfg.sample_step)
        skip = {int(g.owner[u])} | ({int(g.owner[v])} if not g.is_goal[v] else set())
        others = np.delete(boxes, sorted(skip), axis=0)
        names = [f"x{k}" for k in range(len(others))]
        problems, worst = _geometry(fill_in(path, ValidationRules()), others, names, sc, True,
                                    ValidationRules())
        assert not problems and worst <= ValidationRules().overlap
        assert np.isclose(mo.length, dubins.shortest_one(mo.q0, mo.q1, cfg.r_push)[0])
