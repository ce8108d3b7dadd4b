from __future__ import annotations

import numpy as np
import pytest
from ompl import base as ob

from planners.geometry import dubins as D
from planners.geometry.collision import CollisionWorld, Footprint
from relopush_gym.specs import BoxSpec, CarSpec, Workspace

RHO = 0.29 / np.tan(0.185)
N_PAIRS = 2000


def _random_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack([rng.uniform(0, 4, n), rng.uniform(0, 5.2, n),
                            rng.uniform(-np.pi, np.pi, n)])


def _ang(a: np.ndarray | float) -> np.ndarray:
    return np.abs((np.asarray(a) + np.pi) % (2 * np.pi) - np.pi)


@pytest.fixture
def pairs(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    return _random_poses(rng, N_PAIRS), _random_poses(rng, N_PAIRS)


def _ompl_state(space: ob.DubinsStateSpace, q: np.ndarray) -> ob.State:
    s = space.allocState()
    s.setX(float(q[0]))
    s.setY(float(q[1]))
    s.setYaw(float(q[2]))
    return s


def test_length_and_interpolation_match_ompl(pairs: tuple[np.ndarray, np.ndarray]) -> None:
    q0, q1 = pairs
    batch = D.shortest(q0, q1, RHO)
    space = ob.DubinsStateSpace(RHO)
    out = space.allocState()
    for i in range(N_PAIRS):
        a, b = _ompl_state(space, q0[i]), _ompl_state(space, q1[i])
        assert abs(space.distance(a, b) - batch.length[i]) < 1e-9
        ts = (0.0, 0.25, 0.5, 0.9, 1.0) if i < 500 else (0.5,)
        ours = D.interpolate(q0[i], batch.word[i], batch.segments[i], RHO,
                             np.array(ts) * batch.length[i])
        for t, p in zip(ts, ours, strict=True):
            space.interpolate(a, b, t, out)
            assert abs(out.getX() - p[0]) < 1e-9 and abs(out.getY() - p[1]) < 1e-9
            assert _ang(out.getYaw() - p[2]) < 1e-9


def test_length_properties(pairs: tuple[np.ndarray, np.ndarray]) -> None:
    q0, q1 = pairs
    batch = D.shortest(q0, q1, RHO)
    euclid = np.hypot(*(q1[:, :2] - q0[:, :2]).T)
    assert np.all(batch.length >= euclid - 1e-12)
    assert np.all(batch.segments >= 0.0)
    np.testing.assert_allclose(batch.segments.sum(1), batch.length, rtol=0, atol=1e-12)
    assert set(np.unique(batch.word)) <= set(range(6))
    assert np.all(D.shortest(q0, q0, RHO).length < 1e-12)


def test_samples_endpoints_spacing_curvature(pairs: tuple[np.ndarray, np.ndarray]) -> None:
    q0, q1 = pairs
    batch = D.shortest(q0, q1, RHO)
    step = 0.05
    for i in range(N_PAIRS):
        pts = D.sample(q0[i], batch.word[i], batch.segments[i], RHO, step)
        assert np.abs(pts[0, :2] - q0[i, :2]).max() < 1e-9 and _ang(pts[0, 2] - q0[i, 2]) < 1e-9
        assert np.abs(pts[-1, :2] - q1[i, :2]).max() < 1e-9
        assert _ang(pts[-1, 2] - q1[i, 2]) < 1e-9
        ds = batch.length[i] / (len(pts) - 1)
        assert ds <= step + 1e-12
        chord = np.hypot(*np.diff(pts[:, :2], axis=0).T)
        assert chord.max() <= ds + 1e-9
        dyaw = _ang(np.diff(pts[:, 2]))
        assert dyaw.max() / ds <= (1.0 / RHO) * (1 + 1e-6)


def test_shortest_one_and_path() -> None:
    q0, q1 = np.array([0.0, 0.0, 0.0]), np.array([3.0, 0.0, 0.0])
    length, word, seg = D.shortest_one(q0, q1, 1.0)
    assert length == pytest.approx(3.0) and word in (D.DubinsWord.LSL, D.DubinsWord.RSR)
    assert seg == pytest.approx([0.0, 3.0, 0.0])
    pts = D.path(q0, q1, 1.0, 0.1)
    assert len(pts) == 31 and pts[-1] == pytest.approx(q1)
    # a U-turn: left arc of pi at radius 1 ends 2 m to the left, heading back
    length, word, seg = D.shortest_one(q0, np.array([0.0, 2.0, np.pi]), 1.0)
    assert length == pytest.approx(np.pi) and word == D.DubinsWord.LSL


def test_word_order_is_ompl() -> None:
    assert [w.name for w in D.DubinsWord] == ["LSL", "RSR", "RSL", "LSR", "RLR", "LRL"]


def test_is_long_path_hand_checked() -> None:
    q0 = np.zeros((6, 3))
    q0[:, 2] = [0, 0, 0, np.pi / 2, np.pi / 2, 0]
    q1 = np.array([[10.0, 0, 0], [1.0, 0, np.pi], [3.0, 0, np.pi],
                   [3.9, 0, np.pi / 2], [4.1, 0, np.pi / 2], [0.0, 4.5, np.pi / 2]])
    # thresholds: 0-10, 2-1, 2-3, 4-3.9, 4-4.1, (1+1+sqrt(4-0))-4.5
    assert D.is_long_path(q0, q1, 1.0).tolist() == [True, False, True, False, True, True]
    assert D.is_long_path(q0[:1], q1[:1] * 0.1, 2.0).tolist() == [True]


def test_bad_input_rejected() -> None:
    good = np.zeros(3)
    with pytest.raises(ValueError, match="NaN"):
        D.shortest(np.array([np.nan, 0, 0]), good, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        D.is_long_path(good, np.array([0, np.inf, 0]), 1.0)
    with pytest.raises(ValueError):
        D.shortest(good, good, 0.0)
    with pytest.raises(ValueError):
        D.shortest(np.zeros((2, 3)), np.zeros((3, 3)), 1.0)
    with pytest.raises(ValueError):
        D.sample(good, 0, [1.0, 1.0, 1.0], 1.0, 0.0)
    with pytest.raises(ValueError):
        D.sample(good, 7, [1.0, 1.0, 1.0], 1.0, 0.1)


def test_edges_free_matches_sample_and_check(rng: np.random.Generator) -> None:
    car, box = CarSpec(), BoxSpec()
    fp = Footprint.pushing(car, box)
    boxes = _random_poses(rng, 6)
    world = CollisionWorld(Workspace(4.0, 5.2), boxes, box_size=box.size)
    q0, q1 = _random_poses(rng, 300), _random_poses(rng, 300)
    ahead = rng.uniform(0.3, 1.5, 150)  # half the edges: short forward pushes, mostly free
    q1[:150, 0] = q0[:150, 0] + ahead * np.cos(q0[:150, 2])
    q1[:150, 1] = q0[:150, 1] + ahead * np.sin(q0[:150, 2])
    q1[:150, 2] = q0[:150, 2] + rng.uniform(-0.3, 0.3, 150)
    ignore = rng.integers(-1, 6, size=(300, 2))
    free, length = D.edges_free(q0, q1, RHO, 0.05, world, fp, ignore)
    batch = D.shortest(q0, q1, RHO)
    np.testing.assert_allclose(length, batch.length, atol=1e-12)
    for i in range(300):
        pts = D.sample(q0[i], batch.word[i], batch.segments[i], RHO, 0.05)
        assert free[i] == world.path_free(pts, fp, ignore=ignore[i])
    assert 30 < free.sum() < 270
    # a short, clear straight push inside the room is free; the ignore list matters
    start, end = np.array([[1.0, 1.0, 0.0]]), np.array([[2.5, 1.0, 0.0]])
    blocker = CollisionWorld(Workspace(4.0, 5.2), np.array([[2.0, 1.0, 0.0]]))
    assert D.edges_free(start, end, RHO, 0.05, blocker, fp)[0].tolist() == [False]
    assert D.edges_free(start, end, RHO, 0.05, blocker, fp, np.array([[0]]))[0].tolist() == [True]
    with pytest.raises(ValueError):
        D.edges_free(start, end, RHO, 0.05, blocker, fp, np.array([[3]]))


def test_ompl_adapter_matches_numba_and_handles_pi(rng: np.random.Generator) -> None:
    from planners.geometry import ompl_adapter as O

    q0, q1 = _random_poses(rng, 50), _random_poses(rng, 50)
    batch = D.shortest(q0, q1, RHO)
    for i in range(50):
        assert O.dubins_distance(q0[i], q1[i], RHO) == pytest.approx(batch.length[i], abs=1e-9)
        mid = O.dubins_interpolate(q0[i], q1[i], RHO, [0.5])[0]
        ours = D.interpolate(q0[i], batch.word[i], batch.segments[i], RHO, batch.length[i] / 2)
        assert np.abs(mid[:2] - ours[0, :2]).max() < 1e-9
        assert O.reeds_shepp_distance(q0[i], q1[i], RHO) <= batch.length[i] + 1e-9
    # yaw exactly +pi (outside OMPL's [-pi, pi) SO(2) bounds) is wrapped, not rejected
    assert O.dubins_distance([0, 0, np.pi], [-1, 0, np.pi], 1.0) == pytest.approx(1.0)
    assert O.dubins_distance([0, 0, 3 * np.pi], [-1, 0, -np.pi], 1.0) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="NaN"):
        O.reeds_shepp_distance([0, 0, np.nan], [1, 0, 0], 1.0)
    with pytest.raises(ValueError):
        O.dubins_interpolate([0, 0, 0], [1, 0, 0], 1.0, [1.5])


def test_reeds_shepp_path_cusps_and_ends() -> None:
    from planners.geometry import ompl_adapter as O

    q0, q1 = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.5, 0.0])  # sideways: needs cusps
    poses, dirs, length = O.reeds_shepp_path(q0, q1, 1.0, 0.05)
    assert poses[0] == pytest.approx(q0) and np.abs(poses[-1] - q1).max() < 1e-9
    chord = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    assert chord.max() <= 0.05 + 1e-9
    assert chord.sum() == pytest.approx(length, rel=1e-3)
    switches = np.flatnonzero(np.diff(dirs[:-1]) != 0)
    assert len(switches) >= 1
    # the motion from each pose is along its heading with the recorded sign
    d = np.diff(poses[:, :2], axis=0)
    mid = poses[:-1, 2] + 0.5 * np.angle(np.exp(1j * np.diff(poses[:, 2])))
    along = (d[:, 0] * np.cos(mid) + d[:, 1] * np.sin(mid)) * dirs[:-1]
    assert np.all(along > -1e-9)
    # straight ahead is one forward segment; straight behind one reverse segment
    _, dirs_f, len_f = O.reeds_shepp_path(q0, np.array([1.0, 0.0, 0.0]), 1.0, 0.1)
    _, dirs_b, len_b = O.reeds_shepp_path(q0, np.array([-1.0, 0.0, 0.0]), 1.0, 0.1)
    assert (dirs_f == 1).all() and (dirs_b == -1).all()
    assert len_f == pytest.approx(1.0) and len_b == pytest.approx(1.0)


def test_is_long_path_matches_numpy_formula(pairs: tuple[np.ndarray, np.ndarray]) -> None:
    q0, q1 = pairs
    d = np.hypot(*(q1[:, :2] - q0[:, :2]).T) / RHO
    th = np.arctan2(q1[:, 1] - q0[:, 1], q1[:, 0] - q0[:, 0])
    a, b = np.mod(q0[:, 2] - th, 2 * np.pi), np.mod(q1[:, 2] - th, 2 * np.pi)
    c = np.cos(a) + np.cos(b)
    thres = np.abs(np.sin(a)) + np.abs(np.sin(b)) + np.sqrt(np.maximum(4 - c * c, 0))
    margin = np.abs(thres - d) > 1e-12
    got = D.is_long_path(q0, q1, RHO)
    np.testing.assert_array_equal(got[margin], (thres - d < 0)[margin])
    assert 0.1 < got.mean() < 0.9


def test_first_free_matches_checking_every_candidate(rng: np.random.Generator) -> None:
    world = CollisionWorld(Workspace(4.0, 5.2), np.column_stack(
        [rng.uniform(0.5, 3.5, 5), rng.uniform(0.5, 4.7, 5), np.zeros(5)]),
        sweep_tolerance=0.0004)
    fp = Footprint.pushing(CarSpec(), BoxSpec())
    cand = np.column_stack([rng.uniform(0.6, 3.4, 60), rng.uniform(0.6, 4.6, 60),
                            rng.uniform(-np.pi, np.pi, 60)])
    q1 = np.column_stack([rng.uniform(0.6, 3.4, 6), rng.uniform(0.6, 4.6, 6),
                          rng.uniform(-np.pi, np.pi, 6)])
    starts, counts = np.arange(6) * 10, np.full(6, 10)
    ignore = np.full((6, 1), -1)
    for need_long in (False, True):
        best, length = D.first_free(starts, counts, cand, q1, 1.5496, 0.05, world, fp,
                                         ignore, need_long)
        for e in range(6):
            rows = np.arange(starts[e], starts[e] + counts[e])
            free, lens = D.edges_free(cand[rows], np.repeat(q1[e:e + 1], 10, axis=0),
                                           1.5496, 0.05, world, fp)
            if need_long:
                free &= D.is_long_path(cand[rows], np.repeat(q1[e:e + 1], 10, axis=0),
                                            1.5496)
            hits = np.flatnonzero(free)
            assert best[e] == (rows[hits[0]] if len(hits) else -1)
            if len(hits):
                assert length[e] == pytest.approx(lens[hits[0]])
