from __future__ import annotations

import numpy as np
import pytest

from planners.geometry.collision import CollisionWorld, Footprint
from relopush_gym.geometry import polygons_overlap_depth, rect_corners, square_corners, to_world
from relopush_gym.specs import BoxSpec, CarSpec, Workspace

BIG = Workspace(100.0, 100.0)


def _rect_polygon(pose: np.ndarray, rect: tuple[float, float, float, float]) -> np.ndarray:
    x0, x1, y0, y1 = rect
    local = np.array([[x1, y1], [x0, y1], [x0, y0], [x1, y0]])
    return to_world(pose, local)[0]


def test_sat_agrees_with_polygon_overlap_depth(rng: np.random.Generator) -> None:
    n_checked = n_hit = 0
    for _ in range(3000):
        x0, y0 = rng.uniform(-0.5, 0.0, 2)
        rect = (float(x0), float(x0 + rng.uniform(0.05, 0.8)),
                float(y0), float(y0 + rng.uniform(0.05, 0.6)))
        size = float(rng.uniform(0.05, 0.4))
        pose = np.array([50.0, 50.0, rng.uniform(-np.pi, np.pi)])
        obs = np.array([[50.0 + rng.uniform(-0.8, 0.8), 50.0 + rng.uniform(-0.8, 0.8),
                         rng.uniform(-np.pi, np.pi)]])
        world = CollisionWorld(BIG, obs, box_size=size)
        depth = polygons_overlap_depth(_rect_polygon(pose, rect), square_corners(obs, size)[0])
        if 0.0 < depth < 1e-9:
            continue
        free = bool(world.poses_free(pose, Footprint((rect,)))[0])
        assert free == (depth == 0.0), (rect, size, pose, obs, depth)
        n_checked += 1
        n_hit += depth > 0.0
    assert n_checked > 2900 and 300 < n_hit < n_checked - 300


def test_pushing_footprint_agrees_with_polygons(rng: np.random.Generator) -> None:
    car, box = CarSpec(), BoxSpec()
    fp = Footprint.pushing(car, box)
    poses = np.column_stack([rng.uniform(1, 3, 500), rng.uniform(1, 4, 500),
                             rng.uniform(-np.pi, np.pi, 500)])
    obs = np.array([[2.0, 2.5, 0.3], [1.5, 3.0, 0.0], [2.6, 1.6, 1.0]])
    world = CollisionWorld(Workspace(4.0, 5.2), obs, box_size=box.size)
    got = world.poses_free(poses, fp)
    for i, p in enumerate(poses):
        polys = [_rect_polygon(p, r) for r in fp.rects]
        hit = any(polygons_overlap_depth(pg, sq) > 0.0 for pg in polys
                  for sq in square_corners(obs, box.size))
        corners = np.vstack(polys)
        out = (corners.min(0) < 0).any() or corners[:, 0].max() > 4 or corners[:, 1].max() > 5.2
        assert got[i] == (not hit and not out)
    assert 50 < got.sum() < 450


def test_footprint_constructors() -> None:
    car, box = CarSpec(), BoxSpec()
    assert Footprint.car(car).rects == ((-0.12, 0.30, -0.1425, 0.1425),)
    grown = Footprint.car(car, margin=0.05).rects[0]
    assert grown == pytest.approx((-0.17, 0.35, -0.1925, 0.1925))
    push = Footprint.pushing(car, box)
    assert push.rects[1] == pytest.approx((0.30, 0.45, -0.075, 0.075))
    assert push.reach == pytest.approx(np.hypot(0.45, 0.075))
    with pytest.raises(ValueError):
        Footprint(((0.0, 0.0, -1.0, 1.0),))
    with pytest.raises(ValueError):
        Footprint(())


def test_exact_touching_is_free_and_overlap_collides() -> None:
    fp = Footprint(((-0.25, 0.5, -0.25, 0.25),))
    touching = CollisionWorld(BIG, np.array([[1.75, 1.0, 0.0]]), box_size=0.5)
    assert touching.path_free(np.array([1.0, 1.0, 0.0]), fp)
    overlapping = CollisionWorld(BIG, np.array([[1.75 - 1e-9, 1.0, 0.0]]), box_size=0.5)
    assert not overlapping.path_free(np.array([1.0, 1.0, 0.0]), fp)


def test_wall_bounds_and_margin() -> None:
    ws = Workspace(4.0, 5.0)
    fp = Footprint(((-0.25, 0.5, -0.25, 0.25),))
    world = CollisionWorld(ws)
    poses = np.array([[0.25, 1.0, 0.0], [0.25 - 1e-9, 1.0, 0.0], [3.5, 4.75, 0.0],
                      [3.5 + 1e-9, 4.75, 0.0], [2.0, 0.0, 0.0], [2.0, 2.5, np.pi / 2]])
    assert world.poses_free(poses, fp).tolist() == [True, False, True, False, False, True]
    margin = CollisionWorld(ws, wall_margin=0.25)
    assert margin.poses_free(poses, fp).tolist() == [False, False, False, False, False, True]
    assert margin.poses_free(np.array([0.5, 1.0, 0.0]), fp)[0]


def test_rotated_footprint_against_walls() -> None:
    fp = Footprint.car(CarSpec())
    world = CollisionWorld(Workspace(4.0, 5.2))
    pose = np.array([1.0, 5.2 - 0.30, np.pi / 2])  # bumper exactly at the top wall
    corners = rect_corners(pose, 0.30, 0.12, 0.1425)[0]
    assert corners[:, 1].max() == pytest.approx(5.2)
    assert world.poses_free(pose - [0, 1e-9, 0], fp)[0]
    assert not world.poses_free(pose + [0, 1e-6, 0], fp)[0]


def test_ignore_without_with_obstacles() -> None:
    fp = Footprint.car(CarSpec())
    obs = np.array([[2.0, 2.0, 0.0], [3.0, 3.0, 0.0]])
    world = CollisionWorld(Workspace(4.0, 5.2), obs)
    pose = np.array([1.8, 2.0, 0.0])
    assert not world.poses_free(pose, fp)[0]
    assert world.poses_free(pose, fp, ignore=[0])[0]
    assert world.poses_free(pose, fp, ignore=[-1, 0])[0]
    assert world.without([0]).n_obstacles == 1
    assert world.without([0]).poses_free(pose, fp)[0]
    grown = world.without([0]).with_obstacles(np.array([1.8, 2.0, 0.7]))
    assert grown.n_obstacles == 2 and not grown.poses_free(pose, fp)[0]
    assert world.n_obstacles == 2  # the original is untouched
    with pytest.raises(ValueError):
        world.obstacles[0, 0] = 5.0
    with pytest.raises(ValueError):
        world.poses_free(pose, fp, ignore=[7])


def test_first_collision_and_path_free() -> None:
    fp = Footprint.car(CarSpec())
    world = CollisionWorld(Workspace(4.0, 5.2), np.array([[2.0, 1.0, 0.0]]))
    xs = np.linspace(0.5, 3.5, 31)
    poses = np.column_stack([xs, np.ones_like(xs), np.zeros_like(xs)])
    first = world.first_collision(poses, fp)
    free = world.poses_free(poses, fp)
    assert first == int(np.argmin(free)) and first > 0
    assert not world.path_free(poses, fp)
    assert world.path_free(poses[:first], fp)
    assert world.first_collision(poses[:first], fp) == -1


def test_obstacle_margin_inflates() -> None:
    fp = Footprint.car(CarSpec())
    pose = np.array([1.0, 1.0, 0.0])
    obs = np.array([[1.0 + 0.30 + 0.075 + 0.04, 1.0, 0.0]])
    assert CollisionWorld(BIG, obs).path_free(pose, fp)
    assert not CollisionWorld(BIG, obs, obstacle_margin=0.05).path_free(pose, fp)


def test_bad_input_rejected() -> None:
    fp = Footprint.car(CarSpec())
    world = CollisionWorld(Workspace())
    with pytest.raises(ValueError, match="NaN"):
        world.poses_free(np.array([np.nan, 1.0, 0.0]), fp)
    with pytest.raises(ValueError, match="shape"):
        world.poses_free(np.zeros((3, 2)), fp)
    with pytest.raises(ValueError):
        CollisionWorld(Workspace(), np.array([[np.inf, 0.0, 0.0]]))
    with pytest.raises(ValueError):
        CollisionWorld(Workspace(), wall_margin=-0.1)


def test_path_free_agrees_with_first_collision(rng: np.random.Generator) -> None:
    fp = Footprint.pushing(CarSpec(), BoxSpec())
    world = CollisionWorld(Workspace(4.0, 5.2), np.column_stack(
        [rng.uniform(0, 4, 6), rng.uniform(0, 5.2, 6), rng.uniform(-3, 3, 6)]))
    outcomes = set()
    for _ in range(300):
        a, b = rng.uniform([0.3, 0.3, -3], [3.7, 4.9, 3], size=(2, 3))
        n = int(rng.integers(1, 60))
        path = a + (b - a) * np.linspace(0, 1, n)[:, None]
        free = world.path_free(path, fp)
        assert free == (world.first_collision(path, fp) < 0)
        assert free == bool(world.poses_free(path, fp).all())
        outcomes.add(free)
    assert outcomes == {True, False}
