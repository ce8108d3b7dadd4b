"""Bad actions raise a ValueError subclass and change nothing; out-of-Box ones are clipped."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

import relopush_gym  # noqa: F401
from relopush_gym.sim.state import InvalidActionError, validate_action

BAD_ACTIONS = [
    np.array([np.nan, 0.0], dtype=np.float32),
    np.array([0.0, np.nan]),
    np.array([np.inf, 0.0]),
    np.array([0.0, -np.inf], dtype=np.float32),
    np.array([0.5]),
    np.array([0.5, 0.5, 0.5]),
    np.array([[0.5, 0.5]]),
    np.array(0.5),
    np.array(["a", "b"]),
    np.array([0.5, 0.5], dtype=object),
    np.array([True, False]),
    np.array([1 + 1j, 0.0]),
    "forward",
    None,
    [0.1, None],
    [[0.1], [0.2, 0.3]],
]


def _twins() -> tuple[gym.Env, gym.Env]:
    a, b = gym.make("ReloPush-m3-v0"), gym.make("ReloPush-m3-v0")
    a.reset(seed=11)
    b.reset(seed=11)
    for act in np.random.default_rng(0).uniform(-1, 1, (20, 2)).astype(np.float32):
        a.step(act)
        b.step(act)
    return a, b


def test_bad_actions_raise_and_leave_the_state_untouched() -> None:
    env, twin = _twins()
    for bad in BAD_ACTIONS:
        with pytest.raises(InvalidActionError):
            env.step(bad)
        assert issubclass(InvalidActionError, ValueError)
    good = np.array([0.7, -0.3], dtype=np.float32)
    assert data_equivalence(env.step(good), twin.step(good), exact=True)
    assert (env.unwrapped.world_state.as_vector() == twin.unwrapped.world_state.as_vector()).all()


@pytest.mark.parametrize("oob", [100.0, 1.0001, 1e30])
def test_out_of_box_actions_are_clipped_to_the_bound(oob: float) -> None:
    env, twin = _twins()
    obs_a, r_a, _, _, info_a = env.step(np.array([oob, -oob], dtype=np.float64))
    obs_b, r_b, _, _, info_b = twin.step(np.array([1.0, -1.0], dtype=np.float32))
    assert (obs_a == obs_b).all() and r_a == r_b
    assert info_a["action_clipped"] and not info_b["action_clipped"]


def test_validate_action_accepts_lists_ints_and_float_dtypes() -> None:
    assert validate_action([0.5, -2]) == (0.5, -1.0, True)
    assert validate_action(np.array([1, 0], dtype=np.int64)) == (1.0, 0.0, False)
    assert validate_action(np.array([0.25, 0.5], dtype=np.float16)) == (0.25, 0.5, False)
