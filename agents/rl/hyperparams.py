"""rl-baselines3-zoo format hyperparameters: one YAML file per algorithm, keyed by env id.

The files in ``agents/rl/hyperparams/`` are read both by :func:`load_hyperparams` and by
``rl_zoo3`` itself (``python -m rl_zoo3.train --algo ppo --env ReloPush-Push1-v0 -conf
agents/rl/hyperparams/ppo.yml --gym-packages relopush_gym``). The zoo's conventions are kept:
``n_timesteps``, ``n_envs``, ``normalize`` (bool or a dict string), ``env_kwargs`` (a dict),
``policy_kwargs`` / ``replay_buffer_kwargs`` (``"dict(...)"`` strings), ``lin_<x>`` schedules;
everything else goes to the algorithm's constructor.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

__all__ = ["HyperparamError", "Hyperparams", "default_config_path", "load_hyperparams",
           "raw_entry"]

#: Keys the zoo handles itself (not constructor arguments).
_ZOO_KEYS = ("n_timesteps", "n_envs", "normalize", "env_kwargs", "policy", "env_wrapper",
             "frame_stack", "callback", "vec_env_wrapper", "monitor_kwargs")
_UNSUPPORTED = ("env_wrapper", "frame_stack", "callback", "vec_env_wrapper")


class HyperparamError(ValueError):
    """A hyperparameter file or entry that cannot be used; the message names it."""


@dataclass(frozen=True)
class Hyperparams:
    """One zoo entry, resolved.

    Attributes:
        policy: SB3 policy name (``MlpPolicy``, ``MultiInputPolicy``).
        n_timesteps: The entry's training budget [env steps].
        n_envs: Parallel envs.
        normalize: ``VecNormalize`` keyword arguments, or None for no normalisation.
        env_kwargs: ``gym.make`` keyword arguments.
        algo_kwargs: Constructor arguments of the algorithm (schedules resolved).
        source: File the entry came from.
    """

    policy: str
    n_timesteps: int
    n_envs: int
    normalize: dict[str, Any] | None
    env_kwargs: dict[str, Any]
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    source: str = ""


def default_config_path(algo: str) -> Path:
    """The shipped YAML file of ``algo`` (``agents/rl/hyperparams/<algo>.yml``)."""
    return Path(str(resources.files("agents.rl") / "hyperparams" / f"{algo}.yml"))


def _literal(text: str, key: str) -> Any:
    """Evaluate a zoo ``"dict(a=1, b=[2, 3])"`` string without ``eval``."""
    try:
        node = ast.parse(text.strip(), mode="eval").body
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                and node.func.id == "dict" and not node.args:
            return {kw.arg: _node_value(kw.value) for kw in node.keywords}
        return _node_value(node)
    except (SyntaxError, ValueError) as e:
        raise HyperparamError(f"{key}: cannot read {text!r} ({e})") from None


def _node_value(node: ast.expr) -> Any:
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        return {kw.arg: _node_value(kw.value) for kw in node.keywords}
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
            and node.value.id == "nn":
        import torch.nn as nn

        return getattr(nn, node.attr)
    return ast.literal_eval(node)


def _schedule(value: Any) -> Any:
    """``lin_3e-4`` -> a linear schedule from 3e-4 to 0 (the zoo's convention)."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress: progress * start
    return value


def _normalize(value: Any) -> dict[str, Any] | None:
    if value is True:
        return {}
    if value in (False, None):
        return None
    if isinstance(value, str):
        out = _literal(value, "normalize")
        if not isinstance(out, dict):
            raise HyperparamError(f"normalize: expected a bool or a dict, got {value!r}")
        return out
    raise HyperparamError(f"normalize: expected a bool or a dict, got {value!r}")


def _entry(path: Path, env_id: str) -> dict[str, Any]:
    if not path.is_file():
        raise HyperparamError(f"hyperparameter file not found: {path}")
    with open(path, encoding="utf-8") as f:
        table = yaml.safe_load(f) or {}
    if not isinstance(table, dict):
        raise HyperparamError(f"{path}: expected a mapping of env ids")
    entry = table.get(env_id, table.get("default"))
    if entry is None:
        raise HyperparamError(f"{path}: no entry for {env_id} (and no 'default'); "
                              f"has {', '.join(sorted(table))}")
    return dict(entry)


def raw_entry(algo: str, env_id: str, path: str | Path | None = None) -> dict[str, Any]:
    """The entry of ``env_id`` (or ``default``) as written in the YAML (anchors merged)."""
    return _entry(Path(path) if path is not None else default_config_path(algo), env_id)


def load_hyperparams(algo: str, env_id: str, path: str | Path | None = None) -> Hyperparams:
    """Read the entry of ``env_id`` (or ``default``) from ``path`` or the shipped file.

    Raises:
        HyperparamError: Missing file or entry, or a value that cannot be read.
    """
    src = Path(path) if path is not None else default_config_path(algo)
    raw = _entry(src, env_id)
    bad = [k for k in _UNSUPPORTED if k in raw]
    if bad:
        raise HyperparamError(f"{src}: {env_id}: keys not supported here: {', '.join(bad)}")
    kwargs = {k: v for k, v in raw.items() if k not in _ZOO_KEYS}
    for key in ("policy_kwargs", "replay_buffer_kwargs"):
        if isinstance(kwargs.get(key), str):
            kwargs[key] = _literal(kwargs[key], key)
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    for key in ("learning_rate", "clip_range"):
        if key in kwargs:
            kwargs[key] = _schedule(kwargs[key])
    try:
        return Hyperparams(policy=str(raw.get("policy", "MlpPolicy")),
                           n_timesteps=int(float(raw.get("n_timesteps", 1e6))),
                           n_envs=int(raw.get("n_envs", 1)),
                           normalize=_normalize(raw.get("normalize", False)),
                           env_kwargs=dict(raw.get("env_kwargs") or {}),
                           algo_kwargs=kwargs, source=str(src))
    except (TypeError, ValueError) as e:
        raise HyperparamError(f"{src}: {env_id}: {e}") from None
