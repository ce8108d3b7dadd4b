"""The prerelocation candidate kernel gives bit-for-bit the candidates of the numpy code.

``_reference`` is the numpy implementation the kernel replaced (PreRelocator._rays and
box_candidates before it became a numba kernel); the kernel must reproduce its
headings, distances, centres and contact poses exactly, so plans stay identical.
"""

from __future__ import annotations

import numpy as np

from planners.config import PlannerConfig
from planners.geometry.collision import CollisionWorld, Footprint
from planners.relopush.episode import collision_world
from planners.relopush.prerelocation import PreRelocator
from planners.relopush.push_graph import PushGraph, round_vertices
from planners.relopush.push_poses import (
    axle_behind,
    contact_offset,
    straight_poses,
    vertex_poses,
)
from relopush_gym.tasks.instances import load_scenarios

FloatArray = np.ndarray


def _reach(pre: PreRelocator, n: int, heading: float) -> FloatArray:
    cfg, ws = pre.config, pre.world.workspace
    p = pre.boxes[n]
    u = np.array([np.cos(heading), np.sin(heading)])
    half = pre.box_size / 2.0 * (abs(np.cos(p[2])) + abs(np.sin(p[2]))) + cfg.wall_margin
    with np.errstate(divide="ignore", invalid="ignore"):
        lim = [((ws.width - half - p[0]) if u[0] > 0 else (p[0] - half)) / abs(u[0]),
               ((ws.height - half - p[1]) if u[1] > 0 else (p[1] - half)) / abs(u[1])]
    reach = min(v for v in lim if np.isfinite(v))
    steps = np.arange(1, int(np.floor(reach / cfg.prereloc_step + 1e-9)) + 1)
    return np.asarray(steps * cfg.prereloc_step, dtype=np.float64)


def _rays(pre: PreRelocator, n: int, headings: FloatArray) -> list[FloatArray]:
    cfg = pre.config
    dists = [_reach(pre, n, float(h)) for h in headings]
    starts = axle_behind(np.column_stack([np.repeat(pre.boxes[n:n + 1, :2], 4, axis=0),
                                          headings]), pre.offset)
    stand = pre.world.poses_free(axle_behind(starts, cfg.standoff), pre.car_fp, ignore=[n])
    lines = [straight_poses(s0, float(d[-1]) if len(d) else 0.0, cfg.sample_step)
             for s0, d in zip(starts, dists, strict=True)]
    free = pre.world.poses_free(np.vstack(lines), pre.push_fp, ignore=[n])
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
    return out


def _reference(pre: PreRelocator, graph: PushGraph, r: int) -> list[tuple[FloatArray, ...]]:
    n = int(graph.remaining[r])
    heads = graph.vertices[4 * r: 4 * r + 4, 2]
    parts = [np.column_stack([np.full(len(d), h), d])
             for h, d in zip(heads, _rays(pre, n, heads), strict=True)]
    hd = np.vstack(parts)
    hd = hd[np.argsort(hd[:, 1], kind="stable")]
    centre = pre.boxes[n, :2][None] + hd[:, 1:2] * np.column_stack(
        [np.cos(hd[:, 0]), np.sin(hd[:, 0])])
    c = len(hd)
    q0 = axle_behind(np.column_stack([np.tile(centre, (4, 1)), np.repeat(heads, c)]),
                     pre.offset)
    stand = pre.world.poses_free(axle_behind(q0, pre.config.standoff), pre.car_fp,
                                 ignore=[n]).reshape(4, c)
    along = np.cos(hd[None, :, 0] - heads[:, None]) > 1.0 - 1e-9
    ok = stand | along
    q0 = q0.reshape(4, c, 3)
    return [(hd[ok[k], 0], hd[ok[k], 1], centre[ok[k]], q0[k][ok[k]]) for k in range(4)]


def _relocator(boxes: FloatArray, world: CollisionWorld, scenario_index: int
               ) -> tuple[PreRelocator, PushGraph]:
    sc = load_scenarios("m8", (4.0, 5.2))[scenario_index]
    cfg = PlannerConfig()
    remaining = np.arange(len(boxes), dtype=np.int64)
    goals = vertex_poses(sc.goal_poses())
    verts, owner, is_goal = round_vertices(boxes, goals, remaining)
    offset = contact_offset(sc.car, sc.box_spec)
    graph = PushGraph(remaining, verts, owner, is_goal, offset)
    pre = PreRelocator(boxes, world, Footprint.car(sc.car), Footprint.pushing(sc.car, sc.box_spec),
                       cfg, offset, sc.box_spec.size)
    return pre, graph


def test_kernel_candidates_equal_the_numpy_reference(rng: np.random.Generator) -> None:
    cfg = PlannerConfig()
    checked = 0
    for index in range(6):
        sc = load_scenarios("m8", (4.0, 5.2))[index]
        base = sc.box_poses().astype(np.float64)
        for trial in range(3):  # the paper layout, then boxes nudged and turned at random
            boxes = base.copy()
            if trial:
                boxes[:, :2] += rng.normal(0.0, 0.15, (len(boxes), 2))
                boxes[:, 2] += rng.normal(0.0, 0.3, len(boxes))
                boxes[:, 0] = np.clip(boxes[:, 0], 0.2, 3.8)
                boxes[:, 1] = np.clip(boxes[:, 1], 0.2, 5.0)
            pre, graph = _relocator(boxes, collision_world(sc, cfg, boxes), index)
            for r in range(graph.m):
                got, want = pre.box_candidates(graph, r), _reference(pre, graph, r)
                for g, w in zip(got, want, strict=True):
                    for a, b in zip((g.heading, g.distance, g.centre, g.q0), w, strict=True):
                        assert a.shape == b.shape
                        assert np.array_equal(a, b)
                    checked += len(w[0])
    assert checked > 5000, checked  # the comparison saw many candidates, not empty lists


def test_table_is_every_box_candidates_in_order(rng: np.random.Generator) -> None:
    """The one-call table (all boxes) holds exactly the per-box candidates, box by box."""
    cfg = PlannerConfig()
    for index in range(4):
        sc = load_scenarios("m8", (4.0, 5.2))[index]
        boxes = sc.box_poses().astype(np.float64)
        boxes[:, :2] += rng.normal(0.0, 0.1, (len(boxes), 2))
        pre, graph = _relocator(boxes, collision_world(sc, cfg, boxes), index)
        table, start, count = pre._table(graph)
        parts = [c for r in range(graph.m) for c in pre.box_candidates(graph, r)]
        assert count.tolist() == [len(c.distance) for c in parts]
        assert start.tolist() == np.concatenate([[0], np.cumsum(count)[:-1]]).tolist()
        for name in ("heading", "distance", "centre", "q0"):
            want = np.concatenate([getattr(c, name) for c in parts])
            assert np.array_equal(getattr(table, name), want), name
