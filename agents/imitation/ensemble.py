"""An ensemble of cloned policies as one SB3 actor-critic whose action mean is the members' mean.

Behaviour cloning of the same data with different seeds gives policies whose closed-loop
success differs by several points (docs/imitation.md): each member drifts in its own places.
Averaging the members' mean actions is the classic variance reduction, and with SB3's
Gaussian head it is exact inside one network: member k's actor gives a latent ``h_k`` and its
head the mean ``W_k h_k + b_k``, so concatenating the latents and using the head
``[W_1 ... W_K] / K`` with bias ``mean(b_k)`` gives ``mean_k(W_k h_k + b_k)``.
:class:`EnsemblePolicy` is that network. It is an ordinary ``ActorCriticPolicy`` subclass,
so the PPO zip that :func:`agents.imitation.policy.save_policy` writes loads with
``PPO.load``, predicts, evaluates with the harness and can be fine-tuned with PPO.

The members must share the observation encoding (the parameter-free ego features) and the
actor's widths; the critic is member 0's (BC leaves critics untrained).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import MlpExtractor
from torch import nn

__all__ = ["EnsembleExtractor", "EnsemblePolicy", "combine"]


class EnsembleExtractor(nn.Module):
    """K actor MLPs side by side (latent: their concatenation) and one critic MLP."""

    def __init__(self, features_dim: int, net_arch: Any, activation_fn: type[nn.Module],
                 n_members: int, device: torch.device | str = "auto") -> None:
        super().__init__()
        members = [MlpExtractor(features_dim, net_arch, activation_fn, device)
                   for _ in range(n_members)]
        self.policy_nets = nn.ModuleList([m.policy_net for m in members])
        self.value_net = members[0].value_net
        self.latent_dim_pi = sum(m.latent_dim_pi for m in members)
        self.latent_dim_vf = members[0].latent_dim_vf

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Actor and critic latents."""
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        """The members' actor latents, concatenated."""
        return torch.cat([net(features) for net in self.policy_nets], dim=-1)

    def forward_critic(self, features: torch.Tensor) -> torch.Tensor:
        """The critic latent."""
        out: torch.Tensor = self.value_net(features)
        return out


class EnsemblePolicy(ActorCriticPolicy):
    """``ActorCriticPolicy`` whose actor is ``n_members`` MLPs and whose mean is their mean."""

    def __init__(self, *args: Any, n_members: int = 2, **kwargs: Any) -> None:
        if n_members < 1:
            raise ValueError(f"n_members must be >= 1, got {n_members}")
        self.n_members = n_members
        super().__init__(*args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = EnsembleExtractor(  # type: ignore[assignment]
            self.features_dim, self.net_arch, self.activation_fn, self.n_members, self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return super()._get_constructor_parameters() | {"n_members": self.n_members}


def _check_members(members: Sequence[ActorCriticPolicy]) -> None:
    if not members:
        raise ValueError("an ensemble needs at least one member")
    if any(type(m) is not ActorCriticPolicy for m in members):
        raise ValueError("ensemble members must be plain ActorCriticPolicy networks")
    first = members[0]
    for i, m in enumerate(members[1:], start=1):
        if m.observation_space != first.observation_space or \
                m.action_space != first.action_space:
            raise ValueError(f"member {i}'s spaces differ from member 0's")
        if m.net_arch != first.net_arch or \
                type(m.features_extractor) is not type(first.features_extractor):
            raise ValueError(f"member {i}'s network differs from member 0's")


def _linear(module: nn.Module) -> nn.Linear:
    """The Gaussian head of a continuous-action SB3 policy (a Linear layer)."""
    if not isinstance(module, nn.Linear):
        raise ValueError(f"ensembles need a Linear action head, got {type(module).__name__}")
    return module


def combine(members: Sequence[ActorCriticPolicy], policy_kwargs: dict[str, Any]
            ) -> EnsemblePolicy:
    """The ensemble of ``members`` (equal weights); its mean action is their mean action.

    Args:
        members: Trained policies with identical spaces, features and actor widths.
        policy_kwargs: The members' ``policy_kwargs`` (``bc.policy_kwargs``).

    Raises:
        ValueError: No members, or members that differ in spaces or network.
    """
    _check_members(members)
    first, k = members[0], len(members)
    ens = EnsemblePolicy(first.observation_space, first.action_space, lambda _: 3e-4,
                         n_members=k, **policy_kwargs)
    extractor = ens.mlp_extractor
    assert isinstance(extractor, EnsembleExtractor)
    with torch.no_grad():
        for net, m in zip(extractor.policy_nets, members, strict=True):
            net.load_state_dict(m.mlp_extractor.policy_net.state_dict())
        extractor.value_net.load_state_dict(first.mlp_extractor.value_net.state_dict())
        ens.value_net.load_state_dict(first.value_net.state_dict())
        heads = [_linear(m.action_net) for m in members]
        head = _linear(ens.action_net)
        head.weight.copy_(torch.cat([h.weight for h in heads], 1) / k)
        head.bias.copy_(torch.stack([h.bias for h in heads]).mean(0))
        ens.log_std.copy_(torch.stack([m.log_std for m in members]).mean(0))
    ens.set_training_mode(False)
    return ens
