"""Throughput of RL training here: VecEnv kinds, torch threads, and the env's share of time.

Used by ``relopush rl-bench``; results go to docs/rl.md. The env share is measured by
timing the VecEnv's ``step``/``reset`` inside a real ``learn`` call (the rest is policy
inference, gradient steps and SB3 bookkeeping).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from agents.rl.algos import algo_class
from agents.rl.envs import make_vec_env

__all__ = ["TimedVecEnv", "TrainThroughput", "train_throughput", "vec_throughput"]


class TimedVecEnv(VecEnvWrapper):
    """Accumulates the wall-clock time [s] spent in the wrapped env's reset and step."""

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self.env_s = 0.0

    def reset(self) -> Any:
        """Timed reset."""
        t = time.perf_counter()
        obs = self.venv.reset()
        self.env_s += time.perf_counter() - t
        return obs

    def step_wait(self) -> Any:
        """Timed step (async send + wait)."""
        t = time.perf_counter()
        out = self.venv.step_wait()
        self.env_s += time.perf_counter() - t
        return out

    def step_async(self, actions: np.ndarray) -> None:
        """Timed part of the step that sends the actions."""
        t = time.perf_counter()
        self.venv.step_async(actions)
        self.env_s += time.perf_counter() - t


def vec_throughput(env_id: str, env_kwargs: dict[str, Any], vec: str, n_envs: int,
                   steps: int, seed: int = 0) -> float:
    """Env steps/s of random actions through a ``vec`` VecEnv of ``n_envs`` envs."""
    venv = make_vec_env(env_id, n_envs, seed, env_kwargs, vec)
    try:
        venv.reset()
        rng = np.random.default_rng(seed)
        n_calls = max(1, steps // n_envs)
        t = time.perf_counter()
        for _ in range(n_calls):
            venv.step(rng.uniform(-1, 1, (n_envs, 2)).astype(np.float32))
        return n_calls * n_envs / (time.perf_counter() - t)
    finally:
        venv.close()


@dataclass(frozen=True)
class TrainThroughput:
    """One measured ``learn`` call: env steps/s and the shares of its wall-clock.

    ``env_share``: inside the VecEnv's reset/step; ``update_share``: inside the algorithm's
    ``train`` (gradient updates); the rest is action inference, buffers and SB3 bookkeeping.
    """

    algo: str
    threads: int
    n_envs: int
    steps: int
    wall_s: float
    env_share: float
    update_share: float = 0.0

    @property
    def steps_per_s(self) -> float:
        """Env steps per second of training."""
        return self.steps / self.wall_s


def train_throughput(algo: str, env_id: str, env_kwargs: dict[str, Any], algo_kwargs: dict[str,
                     Any], n_envs: int, steps: int, threads: int,
                     normalize: dict[str, Any] | None = None) -> TrainThroughput:
    """Time ``learn(steps)`` of ``algo`` (after its warm-up: off-policy learning starts)."""
    torch.set_num_threads(threads)
    venv = make_vec_env(env_id, n_envs, 0, env_kwargs, "dummy", normalize=normalize)
    timed = TimedVecEnv(venv)
    model = algo_class(algo)("MlpPolicy", timed, device="cpu", verbose=0, **algo_kwargs)
    warm = int(algo_kwargs.get("learning_starts", 0))
    if warm:
        model.learn(warm)
    timed.env_s = 0.0
    update_s = _time_updates(model)
    t = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    wall = time.perf_counter() - t
    timed.close()
    return TrainThroughput(algo, threads, n_envs, steps, wall, timed.env_s / wall,
                           update_s[0] / wall)


def _time_updates(model: Any) -> list[float]:
    """Wrap ``model.train`` (on the instance) to add its wall-clock [s] to the returned cell."""
    cell, train = [0.0], model.train

    def timed_train(*args: Any, **kwargs: Any) -> Any:
        t = time.perf_counter()
        try:
            return train(*args, **kwargs)
        finally:
            cell[0] += time.perf_counter() - t
    model.train = timed_train
    return cell
