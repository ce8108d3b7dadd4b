"""The network of the chunked policy: k observation frames in, H future actions out.

Action chunking (ACT, Zhao et al. 2023; Diffusion Policy, Chi et al. 2023) predicts a short
sequence of future actions from a short history of observations. A chunk commits the policy
to one manoeuvre for several steps, which a memoryless per-step policy cannot do: at a cusp
of a multi-point turn it has to pick the gear from the pose alone, and regression averages
the two gears to a stall (docs/imitation.md). The network here is a plain MLP, sized for a
CPU: the features of the last k frames (:mod:`agents.imitation.progress_features` or the ego
features), standardised with the training set's mean and standard deviation, concatenated,
and mapped to ``H x A`` actions in ``[-1, 1]`` (tanh).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from agents.imitation.features import ego_features
from agents.imitation.progress_features import progress_features

__all__ = ["CHUNK_FEATURES", "ChunkConfig", "ChunkNet", "frame_features"]

#: Per-frame encodings: ``progress`` (ego + delivered flags + next box), ``ego``.
CHUNK_FEATURES = ("progress", "ego")


@dataclass(frozen=True, slots=True)
class ChunkConfig:
    """Settings of the chunked policy and its training.

    Attributes:
        history: Observation frames k the policy sees (1: the current one only).
        horizon: Future actions H predicted per call.
        execution: ``"ensemble"`` (temporal ensembling: predict every step and average all
            predictions made for this step, ACT) or ``"receding"`` (execute the first
            ``exec_steps`` actions of a chunk, then predict again).
        exec_steps: Receding horizon: actions executed per prediction (<= horizon; unused
            by temporal ensembling).
        ensemble_decay: Temporal ensembling weight ``exp(m j)`` of a chunk's j-th action
            (ACT's m): > 0 favours older predictions (smoother), < 0 newer ones.
        features: Per-frame encoding, one of :data:`CHUNK_FEATURES`.
        hidden: Widths of the MLP's hidden layers.
        head: ``"mlp"`` (regression) or ``"diffusion"`` (:mod:`agents.imitation.diffusion`).
        epochs: Passes over the training windows.
        batch_size: Windows per gradient step.
        learning_rate: AdamW step size at the start; decays linearly to 10 %.
        weight_decay: AdamW weight decay.
        val_fraction: Share of episodes held out for validation.
        seed: Network initialisation and batch order.
        diffusion_steps: Diffusion head: DDPM training timesteps.
        inference_steps: Diffusion head: DDIM steps when acting.
    """

    history: int = 2
    horizon: int = 8
    execution: str = "ensemble"
    exec_steps: int = 4
    ensemble_decay: float = 0.0
    features: str = "progress"
    hidden: tuple[int, ...] = (256, 256, 256)
    head: str = "mlp"
    epochs: int = 30
    batch_size: int = 512
    learning_rate: float = 1e-3
    weight_decay: float = 1e-5
    val_fraction: float = 0.1
    seed: int = 0
    diffusion_steps: int = 50
    inference_steps: int = 8

    def __post_init__(self) -> None:
        if self.history < 1 or self.horizon < 1 or not 1 <= self.exec_steps:
            raise ValueError(f"ChunkConfig needs history, horizon and exec_steps >= 1, got "
                             f"{self.history}, {self.horizon}, {self.exec_steps}")
        if self.execution == "receding" and self.exec_steps > self.horizon:
            raise ValueError(f"ChunkConfig.exec_steps {self.exec_steps} exceeds the horizon "
                             f"{self.horizon}")
        if self.execution not in ("ensemble", "receding"):
            raise ValueError(f"ChunkConfig.execution must be 'ensemble' or 'receding', got "
                             f"{self.execution!r}")
        if self.features not in CHUNK_FEATURES:
            raise ValueError(f"ChunkConfig.features must be one of {CHUNK_FEATURES}, got "
                             f"{self.features!r}")
        if self.head not in ("mlp", "diffusion"):
            raise ValueError(f"ChunkConfig.head must be 'mlp' or 'diffusion', got {self.head!r}")
        if self.epochs < 1 or self.batch_size < 1:
            raise ValueError("ChunkConfig.epochs and batch_size must be >= 1")


def frame_features(obs: torch.Tensor, features: str) -> torch.Tensor:
    """Per-frame features ``(B, D)`` of ``state`` observations ``(B, 6 + 8 N)``."""
    return progress_features(obs) if features == "progress" else ego_features(obs)


def mlp(sizes: list[int]) -> nn.Sequential:
    """Linear layers with ReLU between them (none after the last)."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class ChunkNet(nn.Module):
    """Standardised history features ``(B, k, D)`` -> action chunk ``(B, H, A)`` in [-1, 1].

    Args:
        feature_dim: D, the per-frame feature width.
        act_dim: A.
        config: History, horizon and hidden widths.
    """

    mean: torch.Tensor
    std: torch.Tensor

    def __init__(self, feature_dim: int, act_dim: int, config: ChunkConfig) -> None:
        super().__init__()
        self.k, self.h, self.a = config.history, config.horizon, act_dim
        self.register_buffer("mean", torch.zeros(feature_dim))
        self.register_buffer("std", torch.ones(feature_dim))
        self.body = mlp([config.history * feature_dim, *config.hidden, config.horizon * act_dim])

    def set_normalisation(self, features: torch.Tensor) -> None:
        """Standardise inputs with the mean and std of ``features`` ``(M, D)``."""
        self.mean.copy_(features.mean(dim=0))
        self.std.copy_(features.std(dim=0).clamp_min(1e-3))

    def condition(self, hist: torch.Tensor) -> torch.Tensor:
        """The flat standardised input ``(B, k D)`` of history features ``(B, k, D)``."""
        return ((hist - self.mean) / self.std).reshape(hist.shape[0], -1)

    def forward(self, hist: torch.Tensor) -> torch.Tensor:
        """The predicted chunk ``(B, H, A)``."""
        return torch.tanh(self.body(self.condition(hist))).reshape(-1, self.h, self.a)

    def loss(self, hist: torch.Tensor, target: torch.Tensor, mask: torch.Tensor
             ) -> torch.Tensor:
        """Masked MSE of the chunk (``mask`` ``(B, H)``: 1 where the episode had a step)."""
        err = ((self(hist) - target) ** 2).mean(dim=-1)
        return (err * mask).sum() / mask.sum().clamp_min(1.0)

    def act(self, hist: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """The chunk to execute (the regression head is deterministic)."""
        return self(hist)
