from __future__ import annotations

import numpy as np
import pytest

from planners.clock import planning_clock
from planners.geometry.collision import CollisionWorld, Footprint
from planners.search.hybrid_astar import HybridAStar, HybridAStarConfig, SearchStatus
from relopush_gym.specs import BoxSpec, CarSpec, Workspace

CAR = CarSpec()
FP = Footprint.car(CAR)
R_FREE = 0.29 / np.tan(0.28)


def _ang(a: np.ndarray) -> np.ndarray:
    return np.abs((a + np.pi) % (2 * np.pi) - np.pi)


def _assert_valid(res, start, goal, world, fp, cfg) -> None:  # type: ignore[no-untyped-def]
    assert res.status is SearchStatus.FOUND and res.found
    path = res.path
    assert path.shape[1] == 3 and len(res.directions) == len(path)
    assert np.abs(path[0, :2] - start[:2]).max() < 1e-9 and _ang(path[0, 2] - start[2]) < 1e-9
    assert np.abs(path[-1, :2] - goal[:2]).max() < 1e-6 and _ang(path[-1, 2] - goal[2]) < 1e-6
    assert world.poses_free(path, fp).all()
    chord = np.hypot(*np.diff(path[:, :2], axis=0).T)
    assert chord.max() <= cfg.check_step + 1e-9
    dyaw = _ang(np.diff(path[:, 2]))
    moving = chord > 1e-6
    # arcs: yaw change = arc / r and chord = 2 r sin(arc / 2r) <= arc, hence the 1e-3 slack
    assert np.all(dyaw[moving] <= chord[moving] / cfg.turning_radius * (1 + 1e-3) + 1e-9)
    assert np.all(dyaw[~moving] < 1e-5)  # cusps: no turning on the spot
    assert res.length == pytest.approx(chord.sum(), rel=2e-3)
    assert set(np.unique(res.directions)) <= {-1, 1}
    # directions[k] is the way the car drives from pose k to k + 1
    d = np.diff(path[:, :2], axis=0)
    mid = path[:-1, 2] + 0.5 * np.angle(np.exp(1j * np.diff(path[:, 2])))
    along = (d[:, 0] * np.cos(mid) + d[:, 1] * np.sin(mid)) * res.directions[:-1]
    assert np.all(along > -1e-9)


def test_found_around_boxes_is_valid() -> None:
    boxes = np.array([[2.0, 2.0, 0.0], [2.0, 2.15, 0.0], [2.0, 1.85, 0.0], [1.2, 3.0, 0.4]])
    world = CollisionWorld(Workspace(4.0, 4.0), boxes)
    cfg = HybridAStarConfig()
    start, goal = np.array([1.0, 2.0, 0.0]), np.array([3.0, 2.0, 0.0])
    res = HybridAStar(cfg).plan(start, goal, world, FP)
    _assert_valid(res, start, goal, world, FP, cfg)
    assert res.length > 2.3  # it had to go around the wall of boxes
    again = HybridAStar(cfg).plan(start, goal, world, FP)
    np.testing.assert_array_equal(again.path, res.path)  # deterministic


def test_reverse_used_when_needed() -> None:
    world = CollisionWorld(Workspace(4.0, 4.0))
    cfg = HybridAStarConfig()
    start = np.array([2.0, 0.45, -np.pi / 2])  # bumper 0.15 m from the bottom wall
    goal = np.array([2.0, 2.0, np.pi / 2])
    res = HybridAStar(cfg).plan(start, goal, world, FP)
    _assert_valid(res, start, goal, world, FP, cfg)
    assert (res.directions == -1).any()
    forward_only = HybridAStarConfig(allow_reverse=False, max_expansions=5000)
    res_f = HybridAStar(forward_only).plan(start, goal, world, FP)
    assert res_f.status is SearchStatus.NO_PATH


def test_forward_only_pushing_footprint() -> None:
    box = BoxSpec()
    fp = Footprint.pushing(CAR, box)
    world = CollisionWorld(Workspace(4.0, 5.2), np.array([[2.0, 2.6, 0.0]]))
    cfg = HybridAStarConfig(turning_radius=0.29 / np.tan(0.185), allow_reverse=False)
    start, goal = np.array([0.8, 1.0, np.pi / 2]), np.array([3.0, 4.0, 0.0])
    res = HybridAStar(cfg).plan(start, goal, world, fp)
    _assert_valid(res, start, goal, world, fp, cfg)
    assert (res.directions == 1).all()


def test_invalid_start_and_goal() -> None:
    world = CollisionWorld(Workspace(4.0, 4.0), np.array([[1.2, 1.0, 0.0]]))
    ha = HybridAStar()
    res = ha.plan(np.array([1.0, 1.0, 0.0]), np.array([3.0, 3.0, 0.0]), world, FP)
    assert res.status is SearchStatus.INVALID_START and not res.found
    assert res.path.shape == (0, 3) and res.length == 0.0
    res = ha.plan(np.array([2.0, 3.0, 0.0]), np.array([3.9, 3.0, 0.0]), world, FP)
    assert res.status is SearchStatus.INVALID_GOAL


def test_no_path_to_enclosed_goal() -> None:
    ring = [(2.0 + 0.7 * np.cos(a), 2.0 + 0.7 * np.sin(a), a)
            for a in np.linspace(0, 2 * np.pi, 40, endpoint=False)]
    world = CollisionWorld(Workspace(4.0, 4.0), np.array(ring))
    res = HybridAStar().plan(np.array([0.5, 0.5, 0.0]), np.array([2.0, 2.0, 0.0]), world, FP)
    assert res.status is SearchStatus.NO_PATH


def test_no_path_by_exhausting_the_lattice() -> None:
    # a 0.4 m corridor: the car cannot turn round, and forward-only it cannot face back
    world = CollisionWorld(Workspace(3.0, 0.4))
    cfg = HybridAStarConfig(allow_reverse=False)
    res = HybridAStar(cfg).plan(np.array([0.5, 0.2, 0.0]), np.array([2.0, 0.2, np.pi]), world, FP)
    assert res.status is SearchStatus.NO_PATH and res.expansions > 3


def test_budget_exceeded() -> None:
    boxes = np.array([[2.0, y, 0.0] for y in np.arange(0.5, 3.6, 0.15)])
    world = CollisionWorld(Workspace(4.0, 4.0), boxes)
    start, goal = np.array([1.0, 2.0, 0.0]), np.array([3.0, 2.0, 0.0])
    res = HybridAStar(HybridAStarConfig(max_expansions=3)).plan(start, goal, world, FP)
    assert res.status is SearchStatus.BUDGET_EXCEEDED and res.expansions == 3
    res = HybridAStar().plan(start, goal, world, FP, deadline=planning_clock() - 1.0)
    assert res.status is SearchStatus.BUDGET_EXCEEDED


def test_bad_input() -> None:
    world = CollisionWorld(Workspace())
    with pytest.raises(ValueError, match="NaN"):
        HybridAStar().plan(np.array([np.nan, 1.0, 0.0]), np.zeros(3), world, FP)
    for bad in ({"n_steer": 2}, {"step": 0.0}, {"reverse_penalty": 0.5}, {"yaw_bins": 2},
                {"shot_candidates": 0}, {"shot_length_ratio": 0.9}):
        with pytest.raises(ValueError):
            HybridAStarConfig(**bad)  # type: ignore[arg-type]


def test_numba_reeds_shepp_matches_ompl(rng: np.random.Generator) -> None:
    from ompl import base as ob

    from planners.geometry import reeds_shepp as RS

    space = ob.ReedsSheppStateSpace(R_FREE)
    a, b, out = space.allocState(), space.allocState(), space.allocState()
    n = 3000
    q0 = np.column_stack([rng.uniform(0, 4, n), rng.uniform(0, 5.2, n), rng.uniform(-3.1, 3.1, n)])
    q1 = np.column_stack([rng.uniform(0, 4, n), rng.uniform(0, 5.2, n), rng.uniform(-3.1, 3.1, n)])
    q1[:500] = q0[:500] + rng.normal(0.0, 0.3, (500, 3))  # short, cusp-rich paths
    seg = np.empty(5)
    differ = 0
    for i in range(n):
        for state, q in ((a, q0[i]), (b, q1[i])):
            state.setX(q[0])
            state.setY(q[1])
            state.setYaw((q[2] + np.pi) % (2 * np.pi) - np.pi)
        ptype, length = RS.rs_between(*q0[i], *q1[i], R_FREE, seg)
        assert abs(length - space.distance(a, b)) < 1e-9
        end = RS.rs_point(q0[i], ptype, seg.copy(), R_FREE, length)
        assert np.abs(end[:2] - q1[i, :2]).max() < 1e-9 and _ang(np.array(end[2] - q1[i, 2])) < 1e-9
        space.interpolate(a, b, 0.3, out)
        p = RS.rs_point(q0[i], ptype, seg.copy(), R_FREE, 0.3 * length)
        # Some pairs have two distinct optimal words of exactly equal length (e.g. LRL and its
        # time-flipped reflection); the 1-ulp difference that breaks the tie differs between
        # OMPL's C++ and numba, so there the paths differ while both are optimal and exact.
        differ += abs(p[0] - out.getX()) > 1e-9 or abs(p[1] - out.getY()) > 1e-9
        if i < 500:
            poses, dirs = RS.rs_sample(q0[i], ptype, seg, R_FREE, 0.05)
            assert np.abs(poses[-1, :2] - q1[i, :2]).max() < 1e-9
            chord = np.hypot(*np.diff(poses[:, :2], axis=0).T)
            assert chord.max() <= 0.05 + 1e-9
            assert chord.sum() == pytest.approx(length, rel=1e-3)
            d = np.diff(poses[:, :2], axis=0)
            mid = poses[:-1, 2] + 0.5 * np.angle(np.exp(1j * np.diff(poses[:, 2])))
            along = (d[:, 0] * np.cos(mid) + d[:, 1] * np.sin(mid)) * dirs[:-1]
            assert np.all(along > -1e-12)  # every step moves the way its direction says
    assert differ < 0.05 * n


@pytest.mark.parametrize("reverse", [True, False])
def test_start_equals_goal(reverse: bool) -> None:
    world = CollisionWorld(Workspace(4.0, 4.0))
    pose = np.array([1.0, 1.0, 0.3])
    res = HybridAStar(HybridAStarConfig(allow_reverse=reverse)).plan(pose, pose, world, FP)
    assert res.found and res.length == 0.0 and res.path.shape == (1, 3)
    assert res.directions.tolist() == [1]


def test_fuzz_random_worlds_return_typed_results(rng: np.random.Generator) -> None:
    cfg = HybridAStarConfig(max_expansions=400, time_budget_s=5.0)
    ha = HybridAStar(cfg)
    seen = set()
    for _ in range(40):
        boxes = np.column_stack([rng.uniform(0, 4, 8), rng.uniform(0, 5.2, 8),
                                 rng.uniform(-np.pi, np.pi, 8)])
        world = CollisionWorld(Workspace(), boxes)
        start = np.array([rng.uniform(0, 4), rng.uniform(0, 5.2), rng.uniform(-4, 4)])
        goal = np.array([rng.uniform(0, 4), rng.uniform(0, 5.2), rng.uniform(-4, 4)])
        res = ha.plan(start, goal, world, FP)
        seen.add(res.status)
        assert res.expansions <= cfg.max_expansions
        if res.found:
            _assert_valid(res, start, goal, world, FP, cfg)
        else:
            assert res.path.shape == (0, 3) and res.length == 0.0
    assert SearchStatus.FOUND in seen and SearchStatus.INVALID_START in seen


@pytest.mark.parametrize("tries", [1, 4, 48])
def test_shot_candidates_give_valid_paths(tries: int) -> None:
    # a slot between a box and the wall: the goal is reached by reversing in
    boxes = np.array([[2.0, 1.0, 0.0], [2.6, 0.3, 0.0], [1.4, 0.3, 0.0]])
    world = CollisionWorld(Workspace(4.0, 4.0), boxes)
    cfg = HybridAStarConfig(shot_candidates=tries, shot_length_ratio=3.0)
    start, goal = np.array([1.0, 3.0, 0.0]), np.array([2.0, 0.45, np.pi / 2])
    res = HybridAStar(cfg).plan(start, goal, world, FP)
    _assert_valid(res, start, goal, world, FP, cfg)


def test_growing_node_arrays_changes_nothing() -> None:
    boxes = np.array([[2.0, y, 0.0] for y in np.arange(0.5, 3.6, 0.15)])
    world = CollisionWorld(Workspace(4.0, 4.0), boxes)
    start, goal = np.array([1.0, 2.0, 0.0]), np.array([3.0, 2.0, np.pi])
    cfg = HybridAStarConfig(time_budget_s=600.0)  # about growth, not time: no wall-clock cap
    big, small = HybridAStar(cfg), HybridAStar(cfg)
    small._initial_nodes = 11  # forces many doublings of the node and heap arrays
    a, b = big.plan(start, goal, world, FP), small.plan(start, goal, world, FP)
    assert a.status == b.status and a.expansions == b.expansions > 5
    np.testing.assert_array_equal(a.path, b.path)


def test_goal_approach_targets_end_with_a_straight_run_into_the_goal() -> None:
    # a slot of boxes on both sides, the wall behind: the car backs straight in
    boxes = [[x, y, 0.0] for x in (2.0 - 0.2375, 2.0 + 0.2375) for y in (0.1, 0.25, 0.4, 0.55)]
    world = CollisionWorld(Workspace(4.0, 4.0), np.array(boxes))
    start, goal = np.array([1.0, 2.5, 0.0]), np.array([2.0, 0.14, np.pi / 2])
    plain = HybridAStar(HybridAStarConfig(goal_approach=()))
    approach = HybridAStar(HybridAStarConfig(goal_approach=(0.1, 0.2, 0.3, 0.4)))
    a, b = plain.plan(start, goal, world, FP), approach.plan(start, goal, world, FP)
    _assert_valid(a, start, goal, world, FP, plain.config)
    _assert_valid(b, start, goal, world, FP, approach.config)
    assert b.expansions < a.expansions and b.length < a.length
    tail = b.path[-4:]  # every approach target is >= 0.1 m out: the last 0.1 m is straight
    assert np.allclose(tail[:, 0], 2.0) and np.allclose(tail[:, 2], np.pi / 2)
    assert (b.directions[-3:] == -1).all()
