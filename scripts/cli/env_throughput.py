"""Throughput measurements of the env and of reference envs (used by ``relopush env-bench``).

Each function measures and returns figures; nothing here prints. Control steps are timed
through ``gym.make`` (with its wrappers, as users run it) under random actions held for 1 s
each, so the car crosses the room and pushes boxes and walls rather than jittering in place.
gym-pusht needs pymunk < 7, so it runs in its own interpreter (a throwaway venv) as a
subprocess executing :data:`PUSHT_SCRIPT`.
"""

from __future__ import annotations

import statistics
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym

#: Timing loop run inside the gym-pusht interpreter; prints steps/s (argv: steps, seed).
PUSHT_SCRIPT = """
import sys, time, numpy as np, gymnasium as gym, gym_pusht
n, seed = int(sys.argv[1]), int(sys.argv[2])
env = gym.make("gym_pusht/PushT-v0", obs_type="state")
env.reset(seed=seed)
env.action_space.seed(seed)
actions = [env.action_space.sample() for _ in range(n)]
t0 = time.perf_counter()
for a in actions:
    obs, r, term, trunc, info = env.step(a)
    if term or trunc:
        env.reset()
print(n / (time.perf_counter() - t0))
"""


@dataclass(frozen=True, slots=True)
class Rate:
    """A throughput: the median over repeats and every repeat's value [1/s]."""

    name: str
    median: float
    runs: tuple[float, ...]


def _held_actions(space: gym.spaces.Space, n: int, seed: int, hold: int) -> list[Any]:
    space.seed(seed)
    return [a for a in (space.sample() for _ in range(n // hold + 1)) for _ in range(hold)][:n]


def step_rate(env_id: str, n_steps: int, seed: int = 0, hold: int = 10,
              clock: Callable[[], float] = time.perf_counter, **kwargs: Any) -> float:
    """Control steps per second of ``gym.make(env_id, **kwargs)``, without rendering.

    ``clock`` is wall time by default; ``time.process_time`` (CPU time of this process)
    gives figures that a loaded shared machine distorts far less.
    """
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    actions = _held_actions(env.action_space, n_steps, seed, hold)
    t0 = clock()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    rate = n_steps / (clock() - t0)
    env.close()
    return rate


def render_rate(env_id: str, n_frames: int, seed: int = 0, **kwargs: Any) -> float:
    """``render()`` calls per second (``rgb_array``: draw plus read-back), one step apart."""
    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    env.reset(seed=seed)
    actions = _held_actions(env.action_space, n_frames, seed, 10)
    total = 0.0
    for a in actions:
        env.step(a)
        t0 = time.perf_counter()
        env.render()
        total += time.perf_counter() - t0
    env.close()
    return n_frames / total


def pusht_rate(python: str, n_steps: int, seed: int = 0, timeout: float = 600.0) -> float:
    """PushT-v0 (obs_type="state") steps per second, run by the interpreter ``python``.

    Raises:
        RuntimeError: The interpreter failed (e.g. gym-pusht is not installed there).
    """
    out = subprocess.run([python, "-c", PUSHT_SCRIPT, str(n_steps), str(seed)],
                         capture_output=True, text=True, timeout=timeout, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"PushT benchmark failed in {python}: {out.stderr.strip()[-500:]}")
    return float(out.stdout.strip().splitlines()[-1])


def interleaved(cases: list[tuple[str, Callable[[], float]]], repeats: int,
                progress: Callable[[str], None] | None = None) -> list[Rate]:
    """Measure every case ``repeats`` times, round-robin, and keep each median.

    Round-robin (case 1, 2, ..., then again) exposes every case to the same background load,
    so same-run ratios (e.g. ReloPush-m8 / PushT) stay meaningful on a shared machine.

    Args:
        cases: ``(name, measure)`` pairs; ``measure()`` returns a rate [1/s].
        repeats: Rounds.
        progress: Called with the case name after each measurement (e.g. a progress bar).
    """
    runs: dict[str, list[float]] = {name: [] for name, _ in cases}
    for _ in range(repeats):
        for name, measure in cases:
            runs[name].append(float(measure()))
            if progress is not None:
                progress(name)
    return [Rate(name, statistics.median(v), tuple(v)) for name, v in runs.items()]


def env_ids() -> list[str]:
    """The registered ReloPush ids, in registration order."""
    import relopush_gym

    return list(relopush_gym.ENV_IDS)
