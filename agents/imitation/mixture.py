"""A Gaussian-mixture action head for behaviour cloning, inside an SB3 actor-critic.

Why: the expert's action is a function of the state *and* of its plan, which the learner
does not see. Where two plans pass through one state (a multi-point turn just before or
after a cusp, backing off to re-align or pushing on), the expert's actions there are
bimodal: forward or back. Fitting the mean by MSE averages the modes to a near-zero speed,
and the learner stalls at a fixed point (docs/imitation.md traces these). A mixture density
network (Bishop 1994) fits K Gaussians with state-dependent weights by maximum likelihood and
acts with the mean of the most probable component, i.e. it picks one mode instead of their
average.

:class:`MixturePolicy` is an ordinary ``ActorCriticPolicy`` subclass whose ``action_net``
is a :class:`MixtureHead`: called as a module it returns the chosen component's mean, so
``predict``, the harness and SB3's Gaussian (for PPO fine-tuning around that mean) work
unchanged; :meth:`MixtureHead.parameters_of` gives the whole mixture for the BC loss.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn

__all__ = ["MixtureHead", "MixturePolicy", "mixture_nll"]

#: Bounds of the components' log standard deviations (normalised action units): below
#: e^-7 the likelihood of near-duplicate labels explodes; above e^1 a component covers the
#: whole action box.
LOG_STD_MIN, LOG_STD_MAX = -7.0, 1.0


class MixtureHead(nn.Module):
    """K diagonal Gaussians over the action with state-dependent weights.

    Args:
        latent_dim: Width of the actor latent.
        action_dim: Action components.
        n_components: K >= 2.
    """

    def __init__(self, latent_dim: int, action_dim: int, n_components: int) -> None:
        super().__init__()
        if n_components < 2:
            raise ValueError(f"a mixture needs n_components >= 2, got {n_components}")
        self.k, self.a = n_components, action_dim
        self.linear = nn.Linear(latent_dim, n_components * (2 * action_dim + 1))
        # Spread the components over the action box and start them narrow-ish (std 0.3),
        # so they do not all begin as one broad Gaussian at the origin, a local optimum
        # of the likelihood that is MSE's averaging again.
        ka = n_components * action_dim
        with torch.no_grad():
            self.linear.weight.mul_(0.1)
            self.linear.bias.zero_()
            self.linear.bias[:ka].uniform_(-0.8, 0.8)
            self.linear.bias[ka:2 * ka].fill_(math.log(0.3))

    def parameters_of(self, latent: torch.Tensor
                      ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Means ``(B, K, A)``, log stds ``(B, K, A)`` and log weights ``(B, K)``."""
        out = self.linear(latent)
        ka = self.k * self.a
        means = out[:, :ka].reshape(-1, self.k, self.a)
        log_std = out[:, ka:2 * ka].reshape(-1, self.k, self.a).clamp(LOG_STD_MIN, LOG_STD_MAX)
        return means, log_std, torch.log_softmax(out[:, 2 * ka:], dim=-1)

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        """The mean of each row's most probable component ``(B, A)``."""
        means, _, log_w = self.parameters_of(latent)
        best = log_w.argmax(dim=-1)
        return means[torch.arange(means.shape[0], device=means.device), best]


def mixture_nll(head: MixtureHead, latent: torch.Tensor, actions: torch.Tensor
                ) -> torch.Tensor:
    """Mean negative log-likelihood of ``actions`` ``(B, A)`` under the mixture."""
    means, log_std, log_w = head.parameters_of(latent)
    z = (actions[:, None, :] - means) * torch.exp(-log_std)
    log_n = -0.5 * (z * z).sum(-1) - log_std.sum(-1) - 0.5 * head.a * math.log(2 * math.pi)
    return -torch.logsumexp(log_w + log_n, dim=-1).mean()


class MixturePolicy(ActorCriticPolicy):
    """``ActorCriticPolicy`` whose action mean is the most probable mixture component's."""

    def __init__(self, *args: Any, n_components: int = 5, **kwargs: Any) -> None:
        self.n_components = n_components
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        shape = self.action_space.shape
        assert shape is not None  # a Box action space (SB3 checked it)
        self.action_net = MixtureHead(self.mlp_extractor.latent_dim_pi, shape[0],
                                      self.n_components)
        # the optimizer SB3 built holds the replaced head's parameters: build it again
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return super()._get_constructor_parameters() | {"n_components": self.n_components}
