"""Nominal paper layouts with jitter, and rejection-sampled random layouts."""

from __future__ import annotations

import numpy as np
import pytest

from relopush_gym.sim.monitor import penetration
from relopush_gym.sim.state import WorldState
from relopush_gym.tasks.instances import load_instances, paper_instance_path
from relopush_gym.tasks.layouts import (
    NOMINAL,
    RandomLayoutParams,
    ScenarioGenerationError,
    nominal_scenario,
    random_scenario,
)
from relopush_gym.tasks.scenario import Placement, Scenario, ScenarioError


@pytest.mark.parametrize("name", sorted(NOMINAL))
def test_jittered_layout_stays_within_five_cm_of_nominal(name: str) -> None:
    rng = np.random.default_rng(0)
    lay = NOMINAL[name]
    for _ in range(50):
        s = nominal_scenario(name, rng)
        for placed, row in zip(s.boxes + s.goals, lay.boxes + lay.goals, strict=True):
            assert placed.name == row[0] and placed.th == row[3]
            if (name, placed.name) == ("m2", "d1"):  # the corner goal: fit_goals moves it
                assert sorted([placed.x, placed.y]) == pytest.approx([0.095, 0.1625])
                continue
            # the jitter range
            lo, eps = 0.085, 1e-12
            for got, nom, size in ((placed.x, row[1], 4.0), (placed.y, row[2], 5.2)):
                lo_b, hi_b = np.clip([nom - 0.05, nom + 0.05], lo, size - lo)
                assert lo_b - eps <= got <= hi_b + eps, (placed, row)
        assert abs(s.robot[0] - lay.robot[0]) <= 0.05 and s.robot[2] == lay.robot[2]
        assert s.assignment == lay.assignment


@pytest.mark.parametrize("name", ["m3", "m4", "m5", "m6", "m8"])
def test_nominal_layouts_match_the_paper_instances(name: str) -> None:
    """The paper's files were drawn from these nominals with the same +-5 cm jitter."""
    nominal = NOMINAL[name]
    for inst in load_instances(paper_instance_path(name)):
        got = np.array([[b.x, b.y] for b in inst.boxes])
        want = np.array([[r[1], r[2]] for r in nominal.boxes])
        assert np.abs(got - want).max() <= 0.05 + 1e-9
        assert tuple(sorted(inst.assignment)) == tuple(sorted(nominal.assignment))


def test_same_generator_state_gives_the_same_layout() -> None:
    a = nominal_scenario("m8", np.random.default_rng(5))
    b = nominal_scenario("m8", np.random.default_rng(5))
    c = nominal_scenario("m8", np.random.default_rng(6))
    assert a == b and a != c


def _check_valid(s: Scenario) -> None:
    start = WorldState(0.0, np.array(s.robot), 0.0, 0.0, s.box_poses())
    pen = penetration(start, s)  # exact SAT depths, prefiltered by bounding circles
    assert pen.body == 0.0 and pen.wall == 0.0, pen
    goals = s.goal_poses()[:, :2]
    gaps = np.linalg.norm(goals[:, None] - goals[None], axis=-1) + 10 * np.eye(len(goals))
    assert gaps.min() >= 0.5
    assert (np.abs(goals - [2.0, 2.6]) <= [2.0 - 0.35, 2.6 - 0.35]).all()


@pytest.mark.slow
def test_random_layouts_are_valid_or_raise(rng: np.random.Generator) -> None:
    for k in range(10_000):
        n = 1 + k % 9
        s = random_scenario(rng, RandomLayoutParams(n_boxes=n))
        assert s.n_boxes == n
        _check_valid(s)
        goals = s.goal_poses()
        assert (np.linalg.norm(goals[:, :2] - s.box_poses()[:, :2], axis=1) >= 0.5).all()


def test_impossible_random_layout_raises_after_bounded_attempts(rng) -> None:
    params = RandomLayoutParams(n_boxes=9, min_separation=2.5, max_tries=20)
    with pytest.raises(ScenarioGenerationError) as e:
        random_scenario(rng, params)
    assert e.value.attempts == 20 and isinstance(e.value, ValueError)


@pytest.mark.parametrize("overlap", [0.0015, 0.01, 0.05, 0.1])
def test_hand_made_overlaps_raise(overlap: float) -> None:
    with pytest.raises(ScenarioError, match="overlap"):
        Scenario(boxes=(Placement("b1", 1.0, 1.0), Placement("b2", 1.15 - overlap, 1.0)),
                 goals=(Placement("d1", 3.0, 3.0), Placement("d2", 3.0, 4.0)),
                 assignment=(("b1", "d1"), ("b2", "d2")), robot=(2.0, 3.0, 0.0))
