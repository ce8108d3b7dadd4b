"""What a run directory holds, and saving/loading a model beside its metadata.

A saved policy is three files with one stem: ``<stem>.zip`` (SB3), ``<stem>.json`` (algo, env
id and the env kwargs it was trained with) and, if it was trained with ``VecNormalize``,
``<stem>.vecnormalize.pkl``. Run directory::

    run.json                 the TrainConfig and the resolved hyperparameters
    model.*                  the final policy
    best.*                   the policy with the best EvalCallback success (then reward)
    checkpoints/latest.*     the last checkpoint (+ latest.replay_buffer.pkl, latest.state.json)
    learning.jsonl           one line per evaluation: steps, wall-clock, success rate, return
    eval.jsonl               the harness's final evaluation (agents.evaluation records)
    monitor/, tb/            Monitor CSVs and TensorBoard logs
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from relopush_gym.files import atomic_path
from relopush_gym.files import write_json as atomic_json

__all__ = ["PolicyFiles", "read_json", "save_policy", "write_json"]


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as sorted, indented JSON atomically (:mod:`relopush_gym.files`)."""
    atomic_json(path, data, indent=1, sort_keys=True)


def read_json(path: Path) -> Any:
    """Read a JSON file."""
    return json.loads(path.read_text(encoding="utf-8"))


#: Where a policy's training started: ``scratch`` (fresh network, no demonstrations),
#: ``demonstrations`` (behaviour cloning / DAgger), ``bc-finetune`` (RL from a BC or DAgger
#: policy), ``finetune`` (RL from another RL model).
ORIGINS = ("scratch", "demonstrations", "bc-finetune", "finetune")


def training_origin(meta: dict[str, Any]) -> str:
    """The ``origin`` of a policy's metadata (older files: inferred from ``algo``/``init``)."""
    if meta.get("origin") in ORIGINS:
        return str(meta["origin"])
    if meta.get("algo") in ("bc", "dagger", "chunk"):  # the imitation learners
        return "demonstrations"
    init = meta.get("init")
    if isinstance(init, dict):
        return "bc-finetune" if init.get("algo") in ("bc", "dagger") else "finetune"
    return "scratch"


@dataclass(frozen=True)
class PolicyFiles:
    """The files of one saved policy, from the path of its ``.zip``."""

    model: Path

    @property
    def stem(self) -> Path:
        """The path without ``.zip``."""
        return self.model.with_suffix("")

    @property
    def meta(self) -> Path:
        """``<stem>.json``: algo, env id, env kwargs."""
        return self.stem.with_name(self.stem.name + ".json")

    @property
    def normalization(self) -> Path:
        """``<stem>.vecnormalize.pkl`` (present only if the run normalised)."""
        return self.stem.with_name(self.stem.name + ".vecnormalize.pkl")

    @property
    def replay_buffer(self) -> Path:
        """``<stem>.replay_buffer.pkl`` (checkpoints of off-policy runs)."""
        return self.stem.with_name(self.stem.name + ".replay_buffer.pkl")

    def read_meta(self) -> dict[str, Any]:
        """The metadata, or ``{}`` if the file is missing (a bare SB3 zip)."""
        return dict(read_json(self.meta)) if self.meta.is_file() else {}


def _atomic(path: Path, save: Any) -> None:
    with atomic_path(path, suffix=path.suffix) as tmp:
        save(tmp)


def save_policy(model: BaseAlgorithm, venv: VecEnv | None, path: Path,
                meta: dict[str, Any], replay_buffer: bool = False) -> PolicyFiles:
    """Save ``model`` (and its normalisation, metadata, optionally replay buffer) atomically.

    Args:
        model: The trained model.
        venv: Its env; its ``VecNormalize`` statistics are saved if it has them.
        path: ``<stem>.zip``.
        meta: JSON-able metadata (algo, env_id, env_kwargs, num_timesteps ...).
        replay_buffer: Also save the replay buffer (off-policy checkpoints).
    """
    files = PolicyFiles(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _atomic(path, lambda tmp: _save_zip(model, tmp))
    if isinstance(venv, VecNormalize):
        _atomic(files.normalization, lambda tmp: venv.save(str(tmp)))
    if replay_buffer and hasattr(model, "save_replay_buffer"):
        _atomic(files.replay_buffer, lambda tmp: _save_buffer(model, tmp))
    write_json(files.meta, meta)
    return files


def _save_zip(model: BaseAlgorithm, tmp: Path) -> None:
    # SB3 appends ".zip" to paths without it; write to a file object to keep the tmp name.
    with open(tmp, "wb") as f:
        model.save(f)


def _save_buffer(model: Any, tmp: Path) -> None:
    with open(tmp, "wb") as f:
        model.save_replay_buffer(f)
