"""Training the chunked policy: windows of k past frames and H future actions per step.

Step t of an episode becomes one training window: the features of frames ``t-k+1 .. t``
(before the episode's first frame, its first frame again, as the policy sees at a reset)
and the actions ``t .. t+H-1`` (past the episode's end masked out of the loss). The
per-frame features are computed once; windows are index arrays into them, so a window
costs no memory of its own. Validation holds out whole episodes.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from numpy.typing import NDArray

from agents.imitation.chunk_net import ChunkConfig, ChunkNet, frame_features
from agents.imitation.data import Demonstrations

logger = logging.getLogger(__name__)

__all__ = ["ChunkHistory", "Windows", "make_net", "train_chunk", "windows"]


@dataclass(frozen=True, slots=True)
class Windows:
    """Index arrays of the training windows of a :class:`Demonstrations`.

    Attributes:
        hist: ``(M, k)`` frame index of each history slot (oldest first).
        future: ``(M, H)`` step index of each future action (clamped to the episode).
        mask: ``(M, H)`` 1 where the future step lies inside the episode.
        episode: ``(M,)`` the episode of each window.
    """

    hist: NDArray[np.int64]
    future: NDArray[np.int64]
    mask: NDArray[np.float32]
    episode: NDArray[np.int64]


def windows(demos: Demonstrations, history: int, horizon: int) -> Windows:
    """The windows of every step (an episode is a run of equal episode numbers)."""
    ep = demos.episodes
    m = len(ep)
    cut = np.flatnonzero(np.diff(ep) != 0) + 1
    starts = np.concatenate([[0], cut])
    ends = np.concatenate([cut, [m]])
    seg = np.repeat(np.arange(starts.size), ends - starts)
    first, last = starts[seg], ends[seg] - 1
    rows = np.arange(m)
    hist = np.maximum(rows[:, None] - np.arange(history - 1, -1, -1)[None], first[:, None])
    fut = rows[:, None] + np.arange(horizon)[None]
    mask = (fut <= last[:, None]).astype(np.float32)
    return Windows(hist, np.minimum(fut, last[:, None]), mask, ep.astype(np.int64))


@dataclass(slots=True)
class ChunkHistory:
    """Per-epoch training and validation loss (masked chunk MSE, or the diffusion loss)."""

    train_loss: list[float] = field(default_factory=list)
    val_loss: list[float] = field(default_factory=list)


def make_net(feature_dim: int, act_dim: int, config: ChunkConfig) -> torch.nn.Module:
    """A fresh network of ``config.head`` (seeded by ``config.seed``)."""
    torch.manual_seed(config.seed)
    if config.head == "diffusion":
        from agents.imitation.diffusion import DiffusionChunkNet

        return DiffusionChunkNet(feature_dim, act_dim, config)
    return ChunkNet(feature_dim, act_dim, config)


def _split(w: Windows, fraction: float, rng: np.random.Generator
           ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    eps = np.unique(w.episode)
    n_val = int(round(fraction * eps.size)) if eps.size > 1 else 0
    is_val = np.isin(w.episode, rng.choice(eps, size=n_val, replace=False))
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


def _features(demos: Demonstrations, config: ChunkConfig) -> torch.Tensor:
    obs = torch.as_tensor(demos.observations)
    with torch.no_grad():
        return torch.cat([frame_features(obs[i:i + 65536], config.features)
                          for i in range(0, len(obs), 65536)])


def train_chunk(demos: Demonstrations, config: ChunkConfig, act_dim: int,
                net: torch.nn.Module | None = None,
                on_epoch: Callable[[int, ChunkHistory], None] | None = None
                ) -> tuple[torch.nn.Module, ChunkHistory]:
    """Train a chunk network on ``demos`` (a fresh one unless ``net`` is given).

    Returns:
        The trained network (in eval mode) and its per-epoch losses.
    """
    rng = np.random.default_rng(config.seed)
    feats = _features(demos, config)
    w = windows(demos, config.history, config.horizon)
    if net is None:
        net = make_net(feats.shape[1], act_dim, config)
        net.set_normalisation(feats)  # type: ignore[operator]
    acts = torch.as_tensor(np.clip(demos.actions, -1.0, 1.0))
    hist, fut, mask = (torch.as_tensor(a) for a in (w.hist, w.future, w.mask))
    train_idx, val_idx = _split(w, config.val_fraction, rng)
    opt = torch.optim.AdamW(net.parameters(), lr=config.learning_rate,
                            weight_decay=config.weight_decay)
    steps = config.epochs * max(1, math.ceil(train_idx.size / config.batch_size))
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda k: 1.0 - 0.9 * min(k / steps, 1.0))
    history = ChunkHistory()

    def batch_loss(i: torch.Tensor) -> torch.Tensor:
        loss: torch.Tensor = net.loss(feats[hist[i]], acts[fut[i]], mask[i])  # type: ignore[operator]
        return loss

    for epoch in range(config.epochs):
        net.train()
        order, total = torch.as_tensor(rng.permutation(train_idx)), 0.0
        for start in range(0, len(order), config.batch_size):
            i = order[start:start + config.batch_size]
            loss = batch_loss(i)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach()) * len(i)
        history.train_loss.append(total / max(len(order), 1))
        history.val_loss.append(_validate(net, batch_loss, val_idx))
        logger.info("chunk epoch %d: train %.5f val %.5f", epoch, history.train_loss[-1],
                    history.val_loss[-1])
        if on_epoch is not None:
            on_epoch(epoch, history)
    net.eval()
    return net, history


def _validate(net: torch.nn.Module, batch_loss: Callable[[torch.Tensor], torch.Tensor],
              val_idx: NDArray[np.int64]) -> float:
    if val_idx.size == 0:
        return math.nan
    net.eval()
    gen = torch.get_rng_state()
    torch.manual_seed(0)  # the diffusion loss draws noise: the same draws every epoch
    with torch.no_grad():
        parts = [(float(batch_loss(torch.as_tensor(c))), c.size)
                 for c in np.array_split(val_idx, max(1, val_idx.size // 4096))]
    torch.set_rng_state(gen)
    return sum(v * n for v, n in parts) / val_idx.size
