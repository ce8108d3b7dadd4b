"""The chunked policy: SB3's ``predict`` contract with a recurrent state, saved as a zip.

:class:`ChunkPolicy` acts on ``state`` observations of a VecEnv of n (or one unbatched
observation) with SB3's ``predict(observation, state, episode_start, deterministic)``. Its
recurrent state is a tuple of arrays, one row per env:

* ``hist`` ``(n, k, 6 + 8 N)``: the last k observations (at an episode start, the first one
  repeated k times);
* ``acc`` ``(n, H, A)`` and ``weight`` ``(n, H)``: what has been planned for the next H
  steps. Temporal ensembling (ACT) predicts a chunk every step and adds action j of it with
  weight ``exp(m j)`` to slot j; the executed action is ``acc[:, 0] / weight[:, 0]``, then
  the slots shift by one. Receding horizon predicts a chunk when slot 0 is empty and fills
  the first ``exec_steps`` slots with it.

``state=None`` or ``episode_start[i]`` true starts row i afresh, as for SB3's recurrent
policies. Callers that drop the returned state (the evaluation harness, the hardware
runner) get :class:`StatefulChunk`, which keeps it between calls. The zip holds
``chunk.json`` (config, sizes, action bounds) and ``weights.pt`` (a torch state dict).
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch

from agents.expert.config import ExecutionStats, ExpertConfig
from agents.imitation.chunk_net import ChunkConfig, frame_features
from agents.imitation.chunk_train import make_net
from relopush_gym.files import atomic_path, write_json

__all__ = ["ChunkPolicy", "StatefulChunk", "load_chunk", "save_chunk", "with_execution"]

State = tuple[np.ndarray, np.ndarray, np.ndarray]


class ChunkPolicy:
    """A trained chunk network acting through SB3's ``predict``.

    Args:
        net: A :class:`~agents.imitation.chunk_net.ChunkNet` (or the diffusion head).
        config: Its settings (history, horizon, execution).
        obs_dim: Width of the ``state`` observation.
        low: Lower action bounds ``(A,)``.
        high: Upper action bounds ``(A,)``.
    """

    def __init__(self, net: torch.nn.Module, config: ChunkConfig, obs_dim: int,
                 low: np.ndarray, high: np.ndarray) -> None:
        self.net, self.config, self.obs_dim = net.eval(), config, obs_dim
        self.low, self.high = np.asarray(low, np.float32), np.asarray(high, np.float32)
        j = np.arange(config.horizon, dtype=np.float64)
        if config.execution == "ensemble":
            self.slot_weight = np.exp(config.ensemble_decay * j).astype(np.float32)
        else:
            self.slot_weight = (j < config.exec_steps).astype(np.float32)

    def initial_state(self, n: int) -> State:
        """An empty state for n envs (every row is filled at its first observation)."""
        c, a = self.config, self.low.size
        return (np.zeros((n, c.history, self.obs_dim), np.float32),
                np.zeros((n, c.horizon, a), np.float32), np.zeros((n, c.horizon), np.float32))

    def predict(self, observation: Any, state: State | None = None,
                episode_start: Any = None, deterministic: bool = True
                ) -> tuple[np.ndarray, State]:
        """Actions ``(n, A)`` (``(A,)`` for one unbatched observation) and the next state."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        obs = obs.reshape(-1, self.obs_dim)
        n = obs.shape[0]
        hist, acc, weight = (self.initial_state(n) if state is None
                             else tuple(np.array(s, copy=True) for s in state))
        fresh = np.ones(n, bool) if state is None else (
            np.zeros(n, bool) if episode_start is None
            else np.asarray(episode_start, bool).reshape(n))
        acc[fresh], weight[fresh] = 0.0, 0.0
        hist = np.concatenate([hist[:, 1:], obs[:, None, :]], axis=1)
        hist[fresh] = obs[fresh, None, :]
        need = (np.ones(n, bool) if self.config.execution == "ensemble"
                else weight[:, 0] <= 0.0)
        if need.any():
            chunk = self._chunk(hist[need], deterministic)
            acc[need] += self.slot_weight[None, :, None] * chunk
            weight[need] += self.slot_weight[None, :]
        action = acc[:, 0] / np.maximum(weight[:, 0:1], 1e-8)
        action = np.clip(action, self.low, self.high).astype(np.float32)
        acc = np.concatenate([acc[:, 1:], np.zeros_like(acc[:, :1])], axis=1)
        weight = np.concatenate([weight[:, 1:], np.zeros_like(weight[:, :1])], axis=1)
        return (action[0] if single else action), (hist, acc, weight)

    def _chunk(self, hist: np.ndarray, deterministic: bool) -> np.ndarray:
        """The network's chunk ``(b, H, A)`` for observation histories ``(b, k, D_obs)``."""
        b, k, d = hist.shape
        with torch.no_grad():
            feats = frame_features(torch.as_tensor(hist.reshape(b * k, d)), self.config.features)
            gen = torch.Generator().manual_seed(0) if deterministic else None
            out = self.net.act(feats.reshape(b, k, -1), gen)  # type: ignore[operator]
        return np.asarray(out.numpy(), dtype=np.float32)


class StatefulChunk:
    """A :class:`ChunkPolicy` for callers that drop ``predict``'s state: it keeps it.

    It also has the attributes the evaluation harness reads from the expert (a learned
    policy never gives up and has no plan, as :class:`agents.imitation.policy.LearnedPolicy`).
    Pass ``episode_start`` true at every reset.
    """

    failed = False
    finished = False

    def __init__(self, policy: ChunkPolicy) -> None:
        self.policy = policy
        self.state: State | None = None
        self.stats, self.config = ExecutionStats(), ExpertConfig()

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The wrapped ``predict`` with the kept state (or ``state`` when one is given)."""
        action, self.state = self.policy.predict(
            observation, state if state is not None else self.state, episode_start,
            deterministic)
        return action, self.state


def save_chunk(policy: ChunkPolicy, path: str | Path, info: dict[str, Any] | None = None
               ) -> Path:
    """Write the policy as a zip (atomically), with ``info`` as JSON beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {"config": asdict(policy.config), "obs_dim": policy.obs_dim,
            "low": policy.low.tolist(), "high": policy.high.tolist(),
            "feature_dim": int(cast(torch.Tensor, policy.net.mean).numel())}
    buf = io.BytesIO()
    torch.save(policy.net.state_dict(), buf)
    with atomic_path(path, suffix=".zip") as tmp:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("chunk.json", json.dumps(meta, indent=1))
            z.writestr("weights.pt", buf.getvalue())
    if info is not None:
        write_json(path.with_suffix(".json"), info, indent=1, default=str)
    return path


def load_chunk(path: str | Path) -> ChunkPolicy:
    """The policy saved by :func:`save_chunk`.

    Raises:
        FileNotFoundError: No such file.
    """
    if not Path(path).is_file():
        raise FileNotFoundError(f"no chunk policy zip at {path}")
    with zipfile.ZipFile(path) as z:
        meta = json.loads(z.read("chunk.json"))
        weights = torch.load(io.BytesIO(z.read("weights.pt")), weights_only=True)
    raw = dict(meta["config"])
    raw["hidden"] = tuple(raw["hidden"])
    config = ChunkConfig(**raw)
    net = make_net(int(meta["feature_dim"]), len(meta["low"]), config)
    net.load_state_dict(weights)
    return ChunkPolicy(net, config, int(meta["obs_dim"]), np.asarray(meta["low"]),
                       np.asarray(meta["high"]))


def with_execution(policy: ChunkPolicy, execution: str, exec_steps: int = 4,
                   ensemble_decay: float = 0.0) -> ChunkPolicy:
    """The same network executed another way (execution is a run-time choice, not trained)."""
    config = replace(policy.config, execution=execution, exec_steps=exec_steps,
                     ensemble_decay=ensemble_decay)
    return ChunkPolicy(policy.net, config, policy.obs_dim, policy.low, policy.high)
