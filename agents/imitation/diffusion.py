"""A diffusion action head for the chunked policy (Diffusion Policy, Chi et al. 2023, CPU-sized).

Instead of regressing the mean chunk, the network learns to denoise chunks: training adds
DDPM noise of a random timestep to a demonstrated chunk and fits the noise by MSE
(epsilon prediction); acting starts from Gaussian noise and runs a few DDIM steps. A
regression head averages two modes of the data (forward or back at a cusp) into a stall;
a denoiser samples one of them. The noise schedules are ``diffusers``' ``DDPMScheduler``
(squared-cosine betas, samples clipped to [-1, 1], the action box) and ``DDIMScheduler``
(deterministic, eta 0); the network is a plain MLP on the standardised history features,
the noisy chunk and a sinusoidal timestep embedding (no U-Net: this runs on a CPU). Needs
the ``diffusion`` extra.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from torch import nn

from agents.imitation.chunk_net import ChunkConfig, mlp

__all__ = ["DiffusionChunkNet"]

_EMBED = 32


def _schedulers(steps: int) -> tuple[Any, Any]:
    try:
        from diffusers import DDIMScheduler, DDPMScheduler
    except ImportError as e:  # the optional extra
        raise ImportError("the diffusion head needs diffusers: pip install -e '.[diffusion]'"
                          ) from e
    ddpm: Any = DDPMScheduler(num_train_timesteps=steps, beta_schedule="squaredcos_cap_v2",
                         clip_sample=True, prediction_type="epsilon")
    return ddpm, DDIMScheduler.from_config(ddpm.config)


def _embed(t: torch.Tensor) -> torch.Tensor:
    """Sinusoidal embedding ``(B, 32)`` of integer timesteps ``(B,)``."""
    freqs = torch.exp(-math.log(1000.0) * torch.arange(_EMBED // 2) / (_EMBED // 2))
    angle = t.float()[:, None] * freqs[None]
    return torch.cat([torch.sin(angle), torch.cos(angle)], dim=1)


class DiffusionChunkNet(nn.Module):
    """Noise prediction ``eps(history, noisy chunk, t)``; :meth:`act` samples a chunk.

    Args:
        feature_dim: Per-frame feature width D.
        act_dim: A.
        config: History, horizon, hidden widths, ``diffusion_steps`` (training timesteps)
            and ``inference_steps`` (DDIM steps when acting).
    """

    mean: torch.Tensor
    std: torch.Tensor

    def __init__(self, feature_dim: int, act_dim: int, config: ChunkConfig) -> None:
        super().__init__()
        self.k, self.h, self.a = config.history, config.horizon, act_dim
        self.inference_steps = config.inference_steps
        self.register_buffer("mean", torch.zeros(feature_dim))
        self.register_buffer("std", torch.ones(feature_dim))
        flat = config.horizon * act_dim
        self.body = mlp([config.history * feature_dim + flat + _EMBED, *config.hidden, flat])
        self.ddpm, self.ddim = _schedulers(config.diffusion_steps)

    def set_normalisation(self, features: torch.Tensor) -> None:
        """Standardise inputs with the mean and std of ``features`` ``(M, D)``."""
        self.mean.copy_(features.mean(dim=0))
        self.std.copy_(features.std(dim=0).clamp_min(1e-3))

    def condition(self, hist: torch.Tensor) -> torch.Tensor:
        """The flat standardised condition ``(B, k D)``."""
        return ((hist - self.mean) / self.std).reshape(hist.shape[0], -1)

    def forward(self, cond: torch.Tensor, noisy: torch.Tensor, t: torch.Tensor
                ) -> torch.Tensor:
        """Predicted noise ``(B, H, A)`` of ``noisy`` chunks at timesteps ``t``."""
        x = torch.cat([cond, noisy.reshape(noisy.shape[0], -1), _embed(t)], dim=1)
        return self.body(x).reshape(-1, self.h, self.a)

    def loss(self, hist: torch.Tensor, target: torch.Tensor, mask: torch.Tensor
             ) -> torch.Tensor:
        """Masked epsilon-prediction MSE at a uniformly drawn timestep per window."""
        noise = torch.randn_like(target)
        t = torch.randint(0, self.ddpm.config.num_train_timesteps, (target.shape[0],))
        noisy = self.ddpm.add_noise(target, noise, t)
        err = ((self(self.condition(hist), noisy, t) - noise) ** 2).mean(dim=-1)
        return (err * mask).sum() / mask.sum().clamp_min(1.0)

    def act(self, hist: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """A chunk ``(B, H, A)`` sampled by DDIM from noise drawn with ``generator``."""
        cond = self.condition(hist)
        x = torch.randn((hist.shape[0], self.h, self.a), generator=generator)
        self.ddim.set_timesteps(self.inference_steps)
        for t in self.ddim.timesteps:
            eps = self(cond, x, torch.full((x.shape[0],), int(t), dtype=torch.long))
            x = self.ddim.step(eps, t, x).prev_sample
        return x.clamp(-1.0, 1.0)
