"""PPO started from a trained policy (e.g. behaviour cloning), with a critic warm-up.

A policy from :mod:`agents.imitation` is saved as a PPO zip whose actor imitates the expert
and whose critic was never trained. Fine-tuning it with PPO as it is lets the first
advantages come from that random critic, which can undo the imitation in a few updates, so
:class:`CriticWarmup` keeps every actor parameter fixed for the first ``steps`` env steps
while the value function learns the imitating policy's returns (the usual remedy in
BC-then-RL fine-tuning). The start policy saw raw observations, so the run normalises
rewards only.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import VecEnv

from relopush_gym.envs.config import EnvConfig

__all__ = ["CriticWarmup", "init_env_kwargs", "warm_started_ppo"]


def init_env_kwargs(path: str | Path) -> dict[str, Any]:
    """The env kwargs the start policy was trained with (its ``.json``).

    A policy whose record names no ``obs_mode`` saw the env's default one (an imitation
    policy on ``state``, say), which then overrides the hyperparameter entry's.
    """
    meta = Path(path).with_suffix(".json")
    kwargs = json.loads(meta.read_text(encoding="utf-8")).get("env_kwargs", {}) \
        if meta.is_file() else {}
    return {"obs_mode": EnvConfig().obs_mode} | (dict(kwargs) if isinstance(kwargs, dict) else {})


def warm_started_ppo(path: str | Path, env: VecEnv, seed: int, tensorboard_log: str,
                     algo_kwargs: dict[str, Any]) -> PPO:
    """A new PPO on ``env`` whose policy is a copy of the one saved at ``path``.

    The network (class, ``policy_kwargs``) is the saved policy's; ``algo_kwargs`` are the
    run's other PPO settings (its ``policy_kwargs`` are ignored).

    Raises:
        FileNotFoundError: No file at ``path``.
        ValueError: The env's observation or action space differs from the policy's.
    """
    if not Path(path).is_file():
        raise FileNotFoundError(f"--init {path}: no such model file")
    src = PPO.load(str(path), device="cpu")
    for name in ("observation_space", "action_space"):
        want, got = getattr(src, name), getattr(env, name)
        if want != got:
            raise ValueError(f"--init {path}: the policy's {name} {want} differs from the "
                             f"env's {got} (pass the env kwargs it was trained with)")
    kwargs = {k: v for k, v in algo_kwargs.items() if k != "policy_kwargs"}
    policy_class = src.policy_class
    if not (isinstance(policy_class, type) and issubclass(policy_class, ActorCriticPolicy)):
        raise ValueError(f"--init {path}: not an actor-critic policy ({policy_class})")
    model = PPO(policy_class, env, policy_kwargs=src.policy_kwargs, seed=seed,
                device="cpu", tensorboard_log=tensorboard_log, verbose=0, **kwargs)
    model.policy.load_state_dict(src.policy.state_dict())
    return model


class CriticWarmup(BaseCallback):
    """Freeze the actor (every parameter outside the value branch) for the first ``steps``.

    The updates on the rollouts of the first ``steps`` env steps train the critic only.

    Frozen parameters get no gradient, so Adam leaves them unchanged; the value network and
    value head keep learning. Counted in total env steps, so a resumed run continues it.
    """

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps
        self.frozen = False

    def _on_training_start(self) -> None:
        self._set_frozen(self.model.num_timesteps < self.steps)

    def _on_rollout_start(self) -> None:
        # the update after a rollout learns from it: unfreeze only once a rollout starts at
        # or past ``steps``, so every update on the first ``steps`` env steps is critic-only
        if self.frozen and self.model.num_timesteps >= self.steps:
            self._set_frozen(False)

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self._set_frozen(False)

    def _set_frozen(self, frozen: bool) -> None:
        policy = self.model.policy
        assert isinstance(policy, ActorCriticPolicy)
        value_branch: list[torch.nn.Module] = [policy.mlp_extractor.value_net, policy.value_net]
        critic = {id(p) for m in value_branch for p in m.parameters()}
        for p in policy.parameters():
            if id(p) not in critic:
                p.requires_grad_(not frozen)
        self.frozen = frozen
