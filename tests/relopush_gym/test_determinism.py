"""Seeded resets and rollouts are reproducible: in one process, across processes, pickled."""

from __future__ import annotations

import hashlib
import os
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

import relopush_gym  # noqa: F401


def _actions(seed: int, n: int) -> np.ndarray:
    """Random actions held for 5 steps each, so the car travels and meets boxes and walls."""
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-1, 1, (n // 5 + 1, 2)), 5, axis=0)[:n].astype(np.float32)


def _rollout(env: gym.Env, seed: int, n: int) -> list[tuple]:
    obs, info = env.reset(seed=seed)
    out: list[tuple] = [(obs, info)]
    for a in _actions(seed, n):
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return out


def trajectory_hash(env_id: str, seed: int, n: int) -> str:
    """SHA-256 of every world state (float64 bytes) of a seeded rollout."""
    env = gym.make(env_id)
    env.reset(seed=seed)
    h = hashlib.sha256(env.unwrapped.world_state.as_vector().tobytes())
    for a in _actions(seed, n):
        env.step(a)
        h.update(env.unwrapped.world_state.as_vector().tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("env_id", ["ReloPush-m3-v0", "ReloPush-m8-v0", "ReloPush-Random-v0",
                                    "ReloPush-Push2-v0", "ReloPush-Reach-v0"])
def test_same_seed_rollouts_are_identical(env_id: str) -> None:
    for seed in range(4):
        a = _rollout(gym.make(env_id), seed, 500)
        b = _rollout(gym.make(env_id), seed, 500)
        assert len(a) == len(b)
        assert data_equivalence(a, b, exact=True)
    c = _rollout(gym.make(env_id), 99, 500)
    assert not data_equivalence(a, c, exact=True)


def test_rollouts_are_identical_across_processes() -> None:
    code = ("import sys; sys.path.insert(0, {root!r}); "
            "from tests.relopush_gym.test_determinism import trajectory_hash; "
            "print(trajectory_hash('ReloPush-m8-v0', 7, 3000), "
            "trajectory_hash('ReloPush-Push2-v0', 7, 300))")
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    hashes = []
    for hash_seed in ("0", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        out = subprocess.run([sys.executable, "-c", code.format(root=root)], env=env,
                             capture_output=True, text=True, check=True, timeout=120)
        hashes.append(out.stdout.strip())
    assert hashes[0] == hashes[1]
    assert len(hashes[0]) == 2 * 64 + 1


def test_reset_restores_the_exact_state_after_steps() -> None:
    env = gym.make("ReloPush-m5-v0")
    firsts = set()
    for seed in range(100):
        obs0, _ = env.reset(seed=seed)
        state0 = env.unwrapped.world_state.as_vector()
        firsts.add(state0.tobytes())
        if seed < 20:
            for a in _actions(seed, 200):
                env.step(a)
            obs1, _ = env.reset(seed=seed)
            assert (obs0 == obs1).all()
            assert (env.unwrapped.world_state.as_vector() == state0).all()
    assert len(firsts) >= 99  # the jitter really randomises the layout


def test_pickle_of_a_fresh_env_replays_exactly() -> None:
    env = gym.make("ReloPush-m4-v0", render_mode="rgb_array")
    env.reset(seed=3)
    env.render()  # a renderer with pygame surfaces must not block pickling
    twin = pickle.loads(pickle.dumps(env))
    a = _rollout(env, 123, 30)
    b = _rollout(twin, 123, 30)
    assert data_equivalence(a, b, exact=True)


def test_pickle_mid_episode_stays_close() -> None:
    """Chipmunk's cached contact impulses are not pickled: close, but not bit-exact."""
    env = gym.make("ReloPush-m3-v0")
    env.reset(seed=4)
    for a in _actions(4, 100):
        env.step(a)
    twin = pickle.loads(pickle.dumps(env))
    for a in _actions(5, 12):  # 1.2 s
        env.step(a)
        twin.step(a)
    d = env.unwrapped.world_state.as_vector() - twin.unwrapped.world_state.as_vector()
    assert np.abs(d).max() <= 1e-3
