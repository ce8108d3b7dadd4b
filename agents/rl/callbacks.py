"""Training callbacks: atomic checkpoints, a learning-curve log, the curriculum's promotion.

Wall-clock time is carried across ``--resume`` by :class:`RunClock`, so learning curves
against wall-clock stay continuous.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from agents.rl.artifacts import save_policy, write_json

__all__ = ["CheckpointCallback", "LearningCurveCallback", "PromotionCallback", "RunClock"]

log = logging.getLogger(__name__)


@dataclass
class RunClock:
    """Training wall-clock time [s], continued from ``offset_s`` (the resumed run's time)."""

    offset_s: float = 0.0
    start: float = field(default_factory=time.perf_counter)

    def elapsed(self) -> float:
        """Seconds of training so far, earlier sessions included."""
        return self.offset_s + time.perf_counter() - self.start


class CheckpointCallback(BaseCallback):
    """Every ``every`` env steps, save the latest checkpoint.

    That is ``checkpoints/latest.*``: model, normalisation, replay buffer for off-policy
    algorithms, and ``latest.state.json`` (steps, wall-clock).
    """

    def __init__(self, path: Path, every: int, clock: RunClock, meta: dict[str, Any],
                 replay_buffer: bool) -> None:
        super().__init__()
        self.path, self.every, self.clock = path, max(1, every), clock
        self.meta, self.replay_buffer = meta, replay_buffer
        self._last = 0

    def _on_training_start(self) -> None:
        self._last = self.num_timesteps  # a resumed run counts from its checkpoint

    def _on_step(self) -> bool:
        if self.num_timesteps - self._last >= self.every:
            self.save()
        return True

    def save(self) -> None:
        """Write the checkpoint now."""
        self._last = self.num_timesteps
        meta = self.meta | {"num_timesteps": int(self.num_timesteps)}
        save_policy(self.model, self.model.get_env(), self.path, meta, self.replay_buffer)
        write_json(self.path.with_name(self.path.stem + ".state.json"),
                   {"num_timesteps": int(self.num_timesteps), "wall_s": self.clock.elapsed()})
        log.info("checkpoint at %d steps: %s", self.num_timesteps, self.path)


class LearningCurveCallback(EvalCallback):
    """An ``EvalCallback`` that also logs the learning curve and keeps the best policy.

    Each evaluation appends a line to ``learning.jsonl`` (env steps, wall-clock, success
    rate, mean return and length); the best policy by success rate (ties: return) is saved
    as ``best.*`` with its normalisation statistics. Evaluations before ``best_from`` env
    steps are logged but never saved as best (a warm-started run's actor is still the start
    policy's during its critic warm-up).
    """

    def __init__(self, eval_env: Any, run_dir: Path, clock: RunClock, meta: dict[str, Any],
                 eval_freq: int, n_eval_episodes: int, stage: str = "",
                 best_from: int = 0) -> None:
        super().__init__(eval_env, n_eval_episodes=n_eval_episodes, eval_freq=eval_freq,
                         log_path=str(run_dir / "eval"), deterministic=True, verbose=0)
        self.run_dir, self.clock, self.meta, self.stage = run_dir, clock, meta, stage
        self._best: tuple[float, float] = (-np.inf, -np.inf)
        self.best_from = best_from

    def _on_step(self) -> bool:
        n_before = len(self.evaluations_timesteps)
        cont = super()._on_step()
        if len(self.evaluations_timesteps) > n_before:
            self._record()
        return cont

    def _record(self) -> None:
        success = float(np.mean(self.evaluations_successes[-1])) \
            if self.evaluations_successes else float("nan")
        row = {"timesteps": int(self.num_timesteps), "wall_s": round(self.clock.elapsed(), 2),
               "success_rate": success, "mean_return": float(self.last_mean_reward),
               "mean_length": float(np.mean(self.evaluations_length[-1])),
               "n_episodes": int(self.n_eval_episodes), "env_id": self.meta.get("env_id"),
               "stage": self.stage}
        with open(self.run_dir / "learning.jsonl", "a", encoding="utf-8") as f:
            f.write(json.dumps(row) + "\n")
        self.logger.record("eval/success_rate_logged", success)
        key = (success, float(self.last_mean_reward))
        if key > self._best and self.num_timesteps > self.best_from:
            self._best = key
            save_policy(self.model, self.model.get_env(), self.run_dir / "best.zip",
                        self.meta | {"num_timesteps": int(self.num_timesteps),
                                     "eval_success_rate": success})


class PromotionCallback(BaseCallback):
    """Stop ``learn`` once the rule holds on the training episodes (the curriculum's gate).

    Args:
        rule: Called with the success flags of the last episodes (newest last); True promotes.
    """

    def __init__(self, rule: Callable[[list[bool]], bool]) -> None:
        super().__init__()
        self.rule = rule
        self.promoted_at: int | None = None

    def _on_step(self) -> bool:
        buf = [bool(x) for x in self.model.ep_success_buffer or ()]
        if self.rule(buf):
            self.promoted_at = int(self.num_timesteps)
            return False
        return True
