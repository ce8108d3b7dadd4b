"""DART-style noise injection: execute a perturbed action, keep the clean one as the label.

Behaviour cloning from clean demonstrations only sees the states the expert visits; a learner
that drifts a little leaves them and has never seen how to come back (compounding error).
DART (Laskey et al. 2017, "DART: Noise Injection for Robust Imitation Learning") perturbs the
*executed* action during collection while recording the expert's own action: the expert is
closed loop (it tracks its plan from the true state and re-plans on drift), so the
demonstrations then show recoveries from the kind of deviations a learner makes.

:class:`ActionNoise` is a ``gym.Wrapper`` placed *inside* the recorder: the recorder stores
the action it was given (the expert's label) and the wrapper steps the env with the perturbed
action, which it reports in ``info["executed_action"]`` (zeros at reset, so the info keys stay
constant as Minari requires), so a stored episode can still be replayed exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["ActionNoise", "NoiseConfig"]


@dataclass(frozen=True, slots=True)
class NoiseConfig:
    """What is added to the executed action (normalised units: the action box is [-1, 1]).

    Attributes:
        sigma: Standard deviation of the Gaussian added to each action component every step
            (0.1 is 0.1 m/s of speed command and 0.045 rad of steering command).
        burst_rate: Probability per step of starting a perturbation burst (0 disables them).
        burst_steps: A burst lasts a uniform number of steps in this closed range.
        burst_scale: During a burst a constant offset, uniform in ``[-burst_scale,
            burst_scale]`` per component, is added on top of the Gaussian.
    """

    sigma: float = 0.0
    burst_rate: float = 0.0
    burst_steps: tuple[int, int] = (3, 10)
    burst_scale: float = 0.5

    def __post_init__(self) -> None:
        if not (self.sigma >= 0.0 and 0.0 <= self.burst_rate <= 1.0
                and self.burst_scale >= 0.0):
            raise ValueError(f"NoiseConfig needs sigma >= 0, burst_rate in [0, 1] and "
                             f"burst_scale >= 0, got {self.sigma}, {self.burst_rate}, "
                             f"{self.burst_scale}")
        lo, hi = self.burst_steps
        if not 1 <= lo <= hi:
            raise ValueError(f"NoiseConfig.burst_steps must be 1 <= lo <= hi, got "
                             f"{self.burst_steps}")

    @property
    def active(self) -> bool:
        """Whether any noise is added."""
        return self.sigma > 0.0 or self.burst_rate > 0.0


class ActionNoise(gym.Wrapper):
    """Steps the env with ``action + noise`` (clipped to the action box).

    Args:
        env: The env to perturb.
        config: The noise.
        seed: Seed of the noise generator; :meth:`reset` with a seed re-seeds it from
            ``(seed, reset seed)``, so an episode's noise depends only on its own seed.
    """

    def __init__(self, env: gym.Env, config: NoiseConfig, seed: int = 0) -> None:
        super().__init__(env)
        self.config, self.seed = config, seed
        #: While true, actions run unperturbed (someone other than the expert drives).
        self.paused = False
        self._rng = np.random.default_rng(seed)
        self._burst_left, self._offset = 0, np.zeros(2)
        self._zero = np.zeros(2, dtype=np.float32)  # the (speed, steer) action

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset the env (and the noise, from the reset seed when one is given)."""
        if kwargs.get("seed") is not None:
            self._rng = np.random.default_rng((self.seed, int(kwargs["seed"])))
        self._burst_left = 0
        obs, info = self.env.reset(**kwargs)
        return obs, {**info, "executed_action": self._zero.copy()}

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        """Step with the perturbed action; ``info["executed_action"]`` is what ran."""
        action = np.asarray(action, dtype=np.float32)
        executed = action if self.paused else self.perturb(action)
        obs, reward, terminated, truncated, info = self.env.step(executed)
        return obs, reward, terminated, truncated, {**info, "executed_action": executed}

    def perturb(self, action: np.ndarray) -> np.ndarray:
        """``action`` plus this step's noise, inside the action box."""
        cfg, shape = self.config, action.shape
        noise = self._rng.normal(0.0, cfg.sigma, shape) if cfg.sigma > 0 else np.zeros(shape)
        if self._burst_left == 0 and cfg.burst_rate > 0 and self._rng.random() < cfg.burst_rate:
            self._burst_left = int(self._rng.integers(cfg.burst_steps[0], cfg.burst_steps[1] + 1))
            self._offset = self._rng.uniform(-cfg.burst_scale, cfg.burst_scale, shape)
        if self._burst_left > 0:
            noise = noise + self._offset
            self._burst_left -= 1
        space = self.action_space
        assert isinstance(space, gym.spaces.Box)
        return np.clip(action + noise, space.low, space.high).astype(np.float32)
