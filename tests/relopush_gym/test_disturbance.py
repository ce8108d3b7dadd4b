"""NudgeWrapper: seeded nudges of random boxes at random simulated times, recorded in info."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401  (registers the envs)
from relopush_gym.envs.disturbance import NudgeConfig, NudgeWrapper
from relopush_gym.geometry import outside_depth, square_corners

CFG = NudgeConfig(distance=(0.03, 0.05), angle=(0.0, math.radians(5.0)), interval=(2.0, 4.0))


def _run(seed: int, steps: int = 150) -> tuple[list[dict[str, float]], list[np.ndarray]]:
    env = NudgeWrapper(gym.make("ReloPush-m4-v0"), CFG)
    _, info = env.reset(seed=seed)
    assert info["nudges"] == 0
    events, boxes = [], []
    for _ in range(steps):
        before = env.unwrapped.world_state.boxes.copy()
        *_, info = env.step(np.zeros(2, dtype=np.float32))
        if "nudge" in info:
            events.append(info["nudge"])
            boxes.append(before)
        assert info["nudges"] == len(events)
    env.close()
    return events, boxes


def test_nudges_come_at_the_drawn_times_and_move_one_box_by_the_drawn_amount() -> None:
    events, before = _run(seed=3)
    assert 150 * 0.1 / 4.0 - 1 <= len(events) <= 150 * 0.1 / 2.0  # every 2-4 s of 15 s
    gaps = np.diff([0.0] + [e["t"] for e in events])
    assert np.all(gaps >= 2.0 - 0.1 - 1e-9) and np.all(gaps <= 4.0 + 0.1 + 1e-9)
    for e in events:
        assert 0.03 - 1e-9 <= math.hypot(e["dx"], e["dy"]) <= 0.05 + 1e-9
        assert abs(e["dyaw"]) <= math.radians(5.0) + 1e-9


def test_the_nudged_box_is_moved_in_the_world_and_stays_in_the_room() -> None:
    env = NudgeWrapper(gym.make("ReloPush-m4-v0"), CFG)
    env.reset(seed=5)
    ws = env.unwrapped.scenario.workspace
    size = env.unwrapped.scenario.box_spec.size
    seen = 0
    for _ in range(80):
        before = env.unwrapped.world_state.boxes.copy()
        *_, info = env.step(np.zeros(2, dtype=np.float32))
        after = env.unwrapped.world_state.boxes
        if "nudge" in info:
            e, k = info["nudge"], int(info["nudge"]["box"])
            np.testing.assert_allclose(after[k, :2] - before[k, :2], [e["dx"], e["dy"]],
                                       atol=2e-3)  # at rest; one physics step after
            seen += 1
        assert float(outside_depth(square_corners(after, size), ws.width, ws.height).max()) \
            <= 1e-3
    assert seen >= 1
    env.close()


def test_the_same_seed_gives_the_same_nudges_and_another_seed_others() -> None:
    a, _ = _run(seed=11)
    b, _ = _run(seed=11)
    c, _ = _run(seed=12)
    assert a == b and a != c


def test_the_env_layout_does_not_depend_on_the_wrapper() -> None:
    plain = gym.make("ReloPush-m4-v0")
    wrapped = NudgeWrapper(gym.make("ReloPush-m4-v0"), CFG)
    plain.reset(seed=7)
    wrapped.reset(seed=7)
    np.testing.assert_array_equal(plain.unwrapped.world_state.boxes,
                                  wrapped.unwrapped.world_state.boxes)


@pytest.mark.parametrize("bad", [{"distance": (0.05, 0.03)}, {"interval": (0.0, 1.0)},
                                 {"tries": 0}, {"angle": (-1.0, 1.0)}])
def test_bad_settings_are_rejected(bad: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        NudgeConfig(**bad)  # type: ignore[arg-type]
