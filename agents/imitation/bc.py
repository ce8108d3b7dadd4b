"""Behaviour cloning in torch on SB3's ``ActorCriticPolicy`` (no ``imitation`` package).

The policy is a plain SB3 actor-critic (so it saves, loads, predicts and can be fine-tuned
with PPO like any SB3 model); BC fits the mean of its Gaussian to the demonstrated actions by
mean squared error. The critic is left untouched. Validation is on whole held-out episodes,
since neighbouring steps of one episode are nearly identical.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.policies import ActorCriticPolicy

from agents.imitation.data import Demonstrations
from agents.imitation.features import EgoFeatures

logger = logging.getLogger(__name__)

__all__ = ["BCConfig", "BCHistory", "OnEpoch", "make_policy", "policy_kwargs", "policy_mean",
           "train_bc"]


#: Observation encodings of :class:`BCConfig`.
FEATURES = ("ego", "ego-static", "flat")


@dataclass(frozen=True, slots=True)
class BCConfig:
    """Settings of :func:`train_bc` and of the policy network.

    Attributes:
        epochs: Passes over the training pairs.
        batch_size: Pairs per gradient step.
        learning_rate: Adam step size at the start; decays linearly to 10 % of it.
        weight_decay: AdamW weight decay.
        hidden: Widths of the actor's hidden layers.
        features: ``"ego"`` (car-relative, :mod:`agents.imitation.features`), ``"ego-static"``
            (the same without the car's speed and steering) or ``"flat"`` (the raw
            observation).
        val_fraction: Share of episodes held out for validation (0 disables it).
        seed: Seed of the network initialisation and of the batch order.
        log_std_init: Initial log standard deviation of the Gaussian (for RL fine-tuning).
    """

    epochs: int = 30
    batch_size: int = 512
    learning_rate: float = 1e-3
    weight_decay: float = 1e-5
    hidden: tuple[int, ...] = (256, 256, 256)
    features: str = "ego"
    val_fraction: float = 0.1
    seed: int = 0
    log_std_init: float = -1.5

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 1:
            raise ValueError(f"BCConfig.epochs and batch_size must be >= 1, got "
                             f"{self.epochs}, {self.batch_size}")
        if self.features not in FEATURES:
            raise ValueError(f"BCConfig.features must be one of {FEATURES}, got "
                             f"{self.features!r}")
        if not 0.0 <= self.val_fraction < 1.0:
            raise ValueError(f"BCConfig.val_fraction must be in [0, 1), got {self.val_fraction}")


@dataclass(slots=True)
class BCHistory:
    """Per-epoch training and validation MSE of the action mean."""

    train_loss: list[float] = field(default_factory=list)
    val_loss: list[float] = field(default_factory=list)


#: Called after every BC epoch with the epoch and the losses so far (progress bars).
OnEpoch = Callable[[int, BCHistory], None]


def policy_kwargs(config: BCConfig) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` of the network (the same for BC and for a PPO zip of it)."""
    kwargs: dict[str, Any] = {"net_arch": {"pi": list(config.hidden), "vf": [64, 64]},
                              "log_std_init": config.log_std_init}
    if config.features.startswith("ego"):
        kwargs["features_extractor_class"] = EgoFeatures
        kwargs["features_extractor_kwargs"] = {"motion": config.features == "ego"}
    return kwargs


def make_policy(observation_space: gym.Space[Any], action_space: gym.Space[Any],
                config: BCConfig) -> ActorCriticPolicy:
    """A fresh SB3 actor-critic for the spaces (ego features for a flat state obs)."""
    torch.manual_seed(config.seed)
    return ActorCriticPolicy(observation_space, action_space, lambda _: 3e-4,
                             **policy_kwargs(config))


def policy_mean(policy: ActorCriticPolicy, obs: torch.Tensor) -> torch.Tensor:
    """The mean action of the policy's Gaussian for a batch (what ``predict`` returns)."""
    features = policy.extract_features(obs, policy.pi_features_extractor)
    assert isinstance(features, torch.Tensor)  # one extractor (not shared) gives one tensor
    result: torch.Tensor = policy.action_net(policy.mlp_extractor.forward_actor(features))
    return result


def _split(demos: Demonstrations, fraction: float, rng: np.random.Generator
           ) -> tuple[np.ndarray, np.ndarray]:
    episodes = np.unique(demos.episodes)
    n_val = int(round(fraction * len(episodes))) if len(episodes) > 1 else 0
    val_eps = rng.choice(episodes, size=n_val, replace=False)
    is_val = np.isin(demos.episodes, val_eps)
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


def _mse(policy: ActorCriticPolicy, obs: torch.Tensor, act: torch.Tensor,
         idx: np.ndarray, batch: int) -> float:
    if idx.size == 0:
        return math.nan
    with torch.no_grad():
        total = sum(float(((policy_mean(policy, obs[i]) - act[i]) ** 2).sum())
                    for i in np.array_split(idx, max(1, idx.size // batch)))
    return total / (idx.size * act.shape[1])


def train_bc(policy: ActorCriticPolicy, demos: Demonstrations, config: BCConfig,
             on_epoch: OnEpoch | None = None) -> BCHistory:
    """Fit the policy's action mean to the demonstrations (in place).

    Args:
        policy: From :func:`make_policy` (or a loaded one, to continue training).
        demos: Observation-action pairs.
        config: Training settings.
        on_epoch: Called after every epoch with its index and the history so far
            (progress bars, checkpoints).

    Returns:
        The per-epoch losses.
    """
    rng = np.random.default_rng(config.seed)
    train_idx, val_idx = _split(demos, config.val_fraction, rng)
    obs = torch.as_tensor(demos.observations, device=policy.device)
    act = torch.as_tensor(np.clip(demos.actions, -1.0, 1.0), device=policy.device)
    params = [p for n, p in policy.named_parameters()
              if not n.startswith(("value_net", "mlp_extractor.value_net"))]
    opt = torch.optim.AdamW(params, lr=config.learning_rate, weight_decay=config.weight_decay)
    steps = config.epochs * max(1, math.ceil(train_idx.size / config.batch_size))
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda k: 1.0 - 0.9 * min(k / steps, 1.0))
    history = BCHistory()
    policy.set_training_mode(True)
    for epoch in range(config.epochs):
        order, total = rng.permutation(train_idx), 0.0
        for start in range(0, order.size, config.batch_size):
            i = order[start:start + config.batch_size]
            loss = ((policy_mean(policy, obs[i]) - act[i]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach()) * i.size
        history.train_loss.append(total / max(order.size, 1))
        history.val_loss.append(_mse(policy, obs, act, val_idx, 4096))
        logger.info("bc epoch %d: train %.5f val %.5f", epoch, history.train_loss[-1],
                    history.val_loss[-1])
        if on_epoch is not None:
            on_epoch(epoch, history)
    policy.set_training_mode(False)
    return history
