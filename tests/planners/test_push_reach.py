"""The box-pose search: its pushes, its kernel against numpy, its paths and its exhaustion."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

from planners.certificate import near_goal
from planners.config import PlannerConfig
from planners.geometry.collision import CollisionWorld, Footprint
from planners.push_reach.search import (
    NO_FACE,
    QUARTER,
    PushReachConfig,
    PushReachSearch,
    canonical,
    closed_mask,
    opening,
)
from planners.relopush.push_poses import axle_behind, box_ahead
from relopush_gym.specs import BoxSpec, CarSpec, Workspace, contact_offset

CAR, BOX, CFG = CarSpec(), BoxSpec(), PlannerConfig()
OFF = contact_offset(CAR, BOX)


def _search(lattice: PushReachConfig | None = None) -> PushReachSearch:
    return PushReachSearch(OFF, CFG.r_push, Footprint.pushing(CAR, BOX), Footprint.car(CAR),
                           CFG.standoff, lattice)


def _room(boxes: np.ndarray | None = None) -> CollisionWorld:
    obs = np.zeros((0, 3)) if boxes is None else boxes
    return CollisionWorld(Workspace(), obs, BOX.size, 0.0, 0.0, CFG.sweep_tolerance)


def test_pushes_are_forward_arcs_within_the_pushing_radius() -> None:
    search = _search()
    box = np.array([[2.0, 2.5, 0.3]])
    car, ends = search.pushes(box)
    lat = search.config
    assert car.shape == (1, 4 * len(lat.curvatures), lat.samples + 1, 3)
    d = np.diff(car[0], axis=1)
    ds = np.hypot(d[..., 0], d[..., 1])
    np.testing.assert_allclose(ds, lat.step / lat.samples, rtol=1e-3)  # chords of short arcs
    along = d[..., 0] * np.cos(car[0, :, :-1, 2]) + d[..., 1] * np.sin(car[0, :, :-1, 2])
    assert np.all(along > 0)  # forward only
    assert np.all(np.abs(d[..., 2]) <= ds / CFG.r_push * (1 + 1e-3))
    starts = box_ahead(car[0, :, 0], OFF)  # every push starts with the box at the bumper
    np.testing.assert_allclose(starts[:, :2], np.repeat(box[:, :2], len(starts), axis=0))
    np.testing.assert_allclose(ends[:, :2], box_ahead(car[0, :, -1], OFF)[:, :2])
    assert np.all((ends[:, 2] >= -QUARTER / 2) & (ends[:, 2] < QUARTER / 2))


def test_canonical_folds_yaw_by_quarter_turns() -> None:
    poses = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -2.0], [0.0, 0.0, 3.5]])
    folded = canonical(poses)
    k = (poses[:, 2] - folded[:, 2]) / QUARTER
    np.testing.assert_allclose(k, np.round(k), atol=1e-12)
    assert np.all(np.abs(folded[:, 2]) <= QUARTER / 2)


def test_one_kernel_layer_matches_a_numpy_reference() -> None:
    """Each kept push: footprint free at every sample, standoff free unless the face is held,
    and the first push into each new cell, in row order."""
    search = _search()
    world = _room(np.array([[2.3, 2.9, 0.0], [1.4, 2.2, 0.4]]))
    rng = np.random.default_rng(3)
    boxes = canonical(np.column_stack([rng.uniform(0.4, 3.6, 60), rng.uniform(0.4, 4.8, 60),
                                       rng.uniform(-np.pi, np.pi, 60)]))
    held = rng.integers(0, NO_FACE + 1, 60)
    from planners.push_reach._state import Grid

    grid = Grid.of(world, search.config.cell, search.config.yaw_cell)
    got = search._expand(boxes, held, grid, world, None)
    car, ends = search.pushes(boxes)
    n_c = len(search.config.curvatures)
    ok = world.poses_free(car.reshape(-1, 3), search.push_fp).reshape(car.shape[:3]).all(axis=2)
    back = axle_behind(car[:, ::n_c, 0].reshape(-1, 3), CFG.standoff)
    stand = world.poses_free(back, search.car_fp).reshape(-1, 4)
    stand |= np.arange(4)[None, :] == held[:, None]
    rows = np.flatnonzero(ok & np.repeat(stand, n_c, axis=1))
    assert 100 < len(rows) < ok.size  # the reference keeps and drops pushes
    lat, shape = search.config, grid.shape
    e = ends[rows]
    face = np.round((car[:, :, -1, 2].reshape(-1)[rows] - e[:, 2]) / QUARTER).astype(int) % 4
    flat = ((np.floor(e[:, 0] / lat.cell).astype(int) * shape[1]
             + np.floor(e[:, 1] / lat.cell).astype(int)) * shape[2]
            + np.floor((e[:, 2] + QUARTER / 2) / lat.yaw_cell).astype(int)) * shape[3] + face
    _, first = np.unique(flat, return_index=True)
    expected = rows[np.sort(first)]  # the first push into each cell, in row order
    np.testing.assert_array_equal(got.parent * car.shape[1] + got.push, expected)
    np.testing.assert_allclose(got.boxes, ends[expected], atol=1e-9)
    np.testing.assert_array_equal(got.held, face[np.sort(first)])


def test_a_found_path_is_a_chain_of_pushes_that_ends_near_the_goal() -> None:
    search, world = _search(), _room()
    start, goal = np.array([2.43, 4.63, 0.0]), np.array([1.95, 3.82, 0.0])
    res = search.run(start, world, partial(near_goal, goal=goal, tolerance=0.05,
                                           yaw_tolerance=np.radians(10)))
    assert res.reached and not res.exhausted and res.box is not None
    assert np.hypot(*(res.box[:2] - goal[:2])) <= 0.05
    boxes = [box_ahead(p[:1], OFF)[0] for p in res.pushes] + [res.box]
    np.testing.assert_allclose(boxes[0][:2], start[:2], atol=1e-9)
    for p, nxt in zip(res.pushes, boxes[1:], strict=True):  # each push moves the box on
        np.testing.assert_allclose(box_ahead(p[-1:], OFF)[0, :2], nxt[:2], atol=1e-9)
        assert world.poses_free(p, search.push_fp).all()
    pairs = zip(res.pushes, res.pushes[1:], strict=False)
    faces = sum(not np.allclose(a[-1], b[0]) for a, b in pairs)
    assert faces >= 1  # this box needs a face change: it starts 0.57 m below the top wall


def test_nearest_first_reaches_the_goal_after_fewer_cells_on_a_valid_chain() -> None:
    search, world = _search(PushReachConfig(batch=64)), _room(np.array([[2.0, 2.6, 0.0]]))
    start, goal = np.array([2.0, 1.0, np.pi / 2]), np.array([2.0, 4.2, np.pi / 2])
    accept = partial(near_goal, goal=goal, tolerance=0.05, yaw_tolerance=np.radians(10))
    wide = search.run(start, world, accept)
    near = search.run(start, world, accept, toward=goal)
    assert wide.reached and near.reached and near.box is not None
    assert near.cells < wide.cells / 2  # breadth first fills the room behind the start too
    assert np.hypot(*(near.box[:2] - goal[:2])) <= 0.05
    prev = start
    for p in near.pushes:  # each push starts where the box is, and is free
        np.testing.assert_allclose(box_ahead(p[:1], OFF)[0, :2], prev[:2], atol=1e-9)
        assert world.poses_free(p, search.push_fp).all()
        prev = box_ahead(p[-1:], OFF)[0]
    np.testing.assert_allclose(prev[:2], near.box[:2], atol=1e-9)


@pytest.mark.parametrize("batch", [1, 7, 512])
def test_nearest_first_exhausts_about_as_many_cells_as_breadth_first(batch: int) -> None:
    """Both keep one state per cell; which one (so what it reaches next) depends on order."""
    search = _search(PushReachConfig(batch=batch))
    start, never = np.array([0.41, 4.68, 0.0]), (lambda b: np.zeros(len(b), bool))
    wide = search.run(start, _room(), never)
    near = search.run(start, _room(), never, toward=np.array([3.0, 1.0]))
    assert wide.exhausted and near.exhausted
    assert abs(near.cells - wide.cells) <= 0.05 * wide.cells


def _face_changes(pushes: tuple[np.ndarray, ...]) -> np.ndarray:
    """``(K, 3)`` rear-axle poses where a path opens a face after the first (face changes)."""
    starts = [p[0] for prev, p in zip(pushes, pushes[1:], strict=False)
              if not np.allclose(prev[-1], p[0])]
    return np.array(starts).reshape(-1, 3)


def test_a_closed_opening_is_never_used_and_closed_mask_agrees() -> None:
    search, world = _search(PushReachConfig(batch=64)), _room()
    start, goal = np.array([2.43, 4.63, 0.0]), np.array([1.95, 3.82, 0.0])
    accept = partial(near_goal, goal=goal, tolerance=0.05, yaw_tolerance=np.radians(10))
    first = search.run(start, world, accept, toward=goal)
    changes = _face_changes(first.pushes)
    assert first.reached and len(changes) >= 1
    shut = (opening(changes[0], OFF),)
    assert closed_mask(changes, OFF, shut, search.config)[0]
    again = search.run(start, world, accept, toward=goal, closed=shut)
    assert again.reached  # another way round, which never opens the closed face there
    assert not closed_mask(_face_changes(again.pushes), OFF, shut, search.config).any()


def test_a_box_in_a_corner_exhausts_its_cells() -> None:
    res = _search().run(np.array([0.41, 4.68, 0.0]), _room(), lambda b: np.zeros(len(b), bool))
    assert res.exhausted and not res.reached and 1 < res.cells < 5000


def test_the_cell_cap_stops_the_search_unexhausted() -> None:
    res = _search(PushReachConfig(max_cells=50)).run(
        np.array([2.0, 2.5, 0.0]), _room(), lambda b: np.zeros(len(b), bool))
    assert not res.exhausted and not res.reached and res.cells > 50


@pytest.mark.parametrize("bad", [dict(cell=0.0), dict(samples=0), dict(curvatures=(1.5,)),
                                 dict(curvatures=()), dict(batch=0)])
def test_bad_lattices_are_rejected(bad: dict) -> None:
    with pytest.raises(ValueError, match="PushReachConfig"):
        PushReachConfig(**bad)
