"""Escape targets: a goal in a pocket that no full primitive leaves (unit and behaviour)."""

from __future__ import annotations

import numpy as np

from planners.geometry.collision import CollisionWorld, Footprint
from planners.search.escape import ESCAPE_MIN_FREE, escape_targets, in_pocket
from planners.search.hybrid_astar import HybridAStar, HybridAStarConfig, SearchStatus
from planners.search.support import kernel_args
from relopush_gym.specs import Workspace

# m8's pocket: the rear bumper 7 mm from the bottom wall, a box 1 cm beyond a full
# primitive ahead (the approach footprint of the planner, the swept check's tolerance)
FP = Footprint(((-0.12, 0.3, -0.1425, 0.1425),))
GOAL = np.array([2.7416, 0.1269, np.pi / 2])
START = np.array([0.45, 1.0, 1.2])
WORLD = CollisionWorld(Workspace(4.0, 5.2), np.array([[2.7416, 0.7519, 0.0],
                                                      [3.65, 0.485, -np.pi / 2]]),
                       sweep_tolerance=0.0004)


def _free_prims(search: HybridAStar, pose: np.ndarray) -> int:
    lat = search.lattice
    return sum(WORLD.path_free(np.vstack([pose[None, :], lat.world_samples(pose, p)]), FP)
               for p in range(lat.prims.shape[0]))


def test_the_goal_is_a_pocket_and_every_escape_target_is_open() -> None:
    search = HybridAStar(HybridAStarConfig())
    assert _free_prims(search, GOAL) == 0
    targets, runs = escape_targets(GOAL, search.config, WORLD, search.lattice,
                                   kernel_args(WORLD, FP))
    assert len(runs) == targets.shape[0] == search.config.escape_targets
    for target, run in zip(targets, runs, strict=True):
        poses, directions, length = run()
        assert _free_prims(search, target) >= ESCAPE_MIN_FREE
        np.testing.assert_allclose(poses[0], target)
        np.testing.assert_allclose(poses[-1], GOAL)
        assert WORLD.path_free(poses, FP)
        assert set(np.unique(directions)) <= {-1, 1} and len(directions) == len(poses)
        chord = np.hypot(*np.diff(poses[:, :2], axis=0).T)
        assert chord.max() <= search.config.check_step + 1e-9
        assert length == np.float64(length) and abs(length - chord.sum()) < 1e-3


def test_only_a_goal_that_no_primitive_leaves_is_a_pocket() -> None:
    search = HybridAStar(HybridAStarConfig())
    coll = kernel_args(WORLD, FP)
    assert in_pocket(GOAL, search.lattice, coll)
    assert not in_pocket(START, search.lattice, coll)
    assert not in_pocket(GOAL + np.array([0.0, 0.25, 0.0]), search.lattice, coll)


def test_escape_targets_end_the_search_that_the_pocket_caps() -> None:
    plain = HybridAStar(HybridAStarConfig(escape_targets=0, max_expansions=3000))
    escape = HybridAStar(HybridAStarConfig(max_expansions=3000))
    a, b = plain.plan(START, GOAL, WORLD, FP), escape.plan(START, GOAL, WORLD, FP)
    assert a.status is SearchStatus.BUDGET_EXCEEDED
    assert b.found and b.expansions < 2 * escape.config.escape_after
    assert WORLD.path_free(b.path, FP)
    np.testing.assert_allclose(b.path[-1], GOAL, atol=1e-9)
    chord = np.hypot(*np.diff(b.path[:, :2], axis=0).T)
    assert abs(b.length - chord.sum()) < 2e-3 * b.length


def test_a_query_that_ends_before_escape_after_is_unchanged() -> None:
    world = CollisionWorld(Workspace(4.0, 4.0), np.array([[2.0, 2.0, 0.3]]))
    start, goal = np.array([0.6, 0.6, 0.0]), np.array([3.2, 3.0, np.pi / 2])
    a = HybridAStar(HybridAStarConfig(escape_targets=0)).plan(start, goal, world, FP)
    b = HybridAStar(HybridAStarConfig()).plan(start, goal, world, FP)
    assert a.found and a.expansions < HybridAStarConfig().escape_after
    assert a.expansions == b.expansions
    np.testing.assert_array_equal(a.path, b.path)


def test_forward_only_searches_get_no_escape_targets() -> None:
    cfg = HybridAStarConfig(allow_reverse=False)
    search = HybridAStar(cfg)
    targets, runs = escape_targets(GOAL, cfg, WORLD, search.lattice, kernel_args(WORLD, FP))
    assert targets.shape == (0, 3) and runs == []
