"""Swept collision checks: nothing between checked poses penetrates more than the tolerance.

Every check is compared against a dense replay with independent geometry
(``relopush_gym.geometry`` polygons and the validator's arc fill-in at 2 mm).
"""

from __future__ import annotations

import numpy as np
import pytest

from planners.geometry import dubins
from planners.geometry.collision import CollisionWorld, Footprint
from planners.geometry.collision_kernels import rect_square_gap
from planners.search.hybrid_astar import HybridAStar, HybridAStarConfig, SearchStatus
from planners.validate import ValidationRules, fill_in
from planners.validate.replay import _geometry
from relopush_gym.specs import BoxSpec, CarSpec, Workspace
from relopush_gym.tasks.scenario import Placement, Scenario

EPS = 0.0004
WS = Workspace(4.0, 5.2)
CAR, BOX = CarSpec(), BoxSpec()
DENSE = ValidationRules(fill_step=0.002, fill_yaw=0.002)


def _penetration(path: np.ndarray, boxes: np.ndarray, pushing: bool) -> float:
    """Deepest overlap [m] with a box or a wall on poses filled in every 2 mm."""
    sc = Scenario((Placement("b1", 2.0, 2.0),), (Placement("d1", 2.0, 3.0),),
                  (("b1", "d1"),), (1.0, 1.0, 0.0), WS, CAR, BOX)
    _, worst = _geometry(fill_in(path, DENSE), boxes, [f"x{k}" for k in range(len(boxes))], sc,
                         pushing, DENSE)
    return worst


def _boxes(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack([rng.uniform(0.5, 3.5, n), rng.uniform(0.5, 4.7, n),
                            rng.uniform(-np.pi, np.pi, n)])


def test_drive_through_a_box_between_samples() -> None:
    path = np.array([[1.0, 1.0, 0.0], [3.6, 1.0, 0.0]])  # 2.6 m, box b in the middle
    boxes = np.array([[2.3, 1.0, 0.0]])
    fp = Footprint.car(CAR)
    assert CollisionWorld(WS, boxes).path_free(path, fp)  # the samples alone are free
    assert not CollisionWorld(WS, boxes, sweep_tolerance=EPS).path_free(path, fp)


def test_gap_is_a_lower_bound_on_distance(rng: np.random.Generator) -> None:
    rect = np.array([-0.12, 0.30, -0.1425, 0.1425])
    for _ in range(500):
        pose = rng.uniform([-1, -1, -np.pi], [1, 1, np.pi])
        ob = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), 0.0, 0.0, 0.075])
        yaw = rng.uniform(-np.pi, np.pi)
        ob[2], ob[3] = np.cos(yaw), np.sin(yaw)
        g = rect_square_gap(pose[0], pose[1], np.cos(pose[2]), np.sin(pose[2]), rect, ob)
        # the gap holds for every point pair: check on dense boundary samples of both
        t = np.linspace(0, 1, 60)[:, None]
        lx = np.concatenate([rect[0] + (rect[1] - rect[0]) * t[:, 0], np.full(60, rect[1]),
                             rect[1] - (rect[1] - rect[0]) * t[:, 0], np.full(60, rect[0])])
        ly = np.concatenate([np.full(60, rect[2]), rect[2] + (rect[3] - rect[2]) * t[:, 0],
                             np.full(60, rect[3]), rect[3] - (rect[3] - rect[2]) * t[:, 0]])
        c, s = np.cos(pose[2]), np.sin(pose[2])
        a = np.column_stack([pose[0] + c * lx - s * ly, pose[1] + s * lx + c * ly])
        h = ob[4]
        bx = np.concatenate([-h + 2 * h * t[:, 0], np.full(60, h), h - 2 * h * t[:, 0],
                             np.full(60, -h)])
        by = np.concatenate([np.full(60, -h), -h + 2 * h * t[:, 0], np.full(60, h),
                             h - 2 * h * t[:, 0]])
        b = np.column_stack([ob[0] + ob[2] * bx - ob[3] * by, ob[1] + ob[3] * bx + ob[2] * by])
        if g > 0:
            dist = np.min(np.hypot(*(a[:, None] - b[None]).transpose(2, 0, 1)))
            assert g <= dist + 1e-9


@pytest.mark.parametrize("pushing", [False, True])
def test_swept_paths_penetrate_less_than_tolerance(rng: np.random.Generator,
                                                   pushing: bool) -> None:
    fp = Footprint.pushing(CAR, BOX) if pushing else Footprint.car(CAR)
    r = 1.5496 if pushing else 1.0085
    n_free = 0
    for _ in range(150):
        boxes = _boxes(rng, 3)
        world = CollisionWorld(WS, boxes, sweep_tolerance=EPS)
        q0 = np.array([rng.uniform(0.6, 3.4), rng.uniform(0.6, 4.6), rng.uniform(-np.pi, np.pi)])
        q1 = np.array([rng.uniform(0.6, 3.4), rng.uniform(0.6, 4.6), rng.uniform(-np.pi, np.pi)])
        path = dubins.path(q0, q1, r, 0.05)
        free = world.path_free(path, fp)
        edge = bool(dubins.edges_free(q0[None], q1[None], r, 0.05, world, fp)[0][0])
        for ok, p in ((free, path), (edge, dubins.path(q0, q1, r, 0.002))):
            if ok:
                n_free += 1
                assert _penetration(p, boxes, pushing) <= EPS + 1e-9
    assert n_free >= 5  # the assertion above ran on that many free paths


def test_hybrid_astar_paths_penetrate_less_than_tolerance(rng: np.random.Generator) -> None:
    search = HybridAStar(HybridAStarConfig(max_expansions=3000))
    fp, found = Footprint.car(CAR), 0
    for _ in range(12):
        boxes = _boxes(rng, 8)
        world = CollisionWorld(WS, boxes, sweep_tolerance=EPS)
        start = np.array([rng.uniform(0.6, 3.4), rng.uniform(0.6, 4.6), 0.0])
        goal = np.array([rng.uniform(0.6, 3.4), rng.uniform(0.6, 4.6), np.pi / 2])
        res = search.plan(start, goal, world, fp)
        if res.status is SearchStatus.FOUND:
            found += 1
            assert _penetration(res.path, boxes, False) <= EPS + 1e-9
    assert found >= 3
