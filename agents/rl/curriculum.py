"""A curriculum: stages of one run (one model), promoted by a success rule.

Default: ``ReloPush-Reach-v0 -> Push1 -> Push2 -> m2 -> m3``. Every stage's observation is
padded to the same width so one network serves all of them (:class:`PadItems`): the car's
6 features, then ``max_items`` slots of the widest per-item feature block plus a presence
flag (Reach's target fills slot 0; absent boxes are zeros with flag 0).

Promotion rule (documented in docs/rl.md): a stage is passed when at least ``threshold`` of
the last ``window`` training episodes *of that stage* succeeded (Monitor ``is_success``,
SB3's ``ep_success_buffer``; default 80 % of 100). A stage that spends ``max_timesteps``
without passing ends the curriculum there ("stalled"): later stages are not trained.
"""

from __future__ import annotations

import collections
import json
import logging
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecNormalize

from agents.rl.artifacts import write_json
from agents.rl.callbacks import PromotionCallback, RunClock
from agents.rl.envs import make_vec_env
from agents.rl.train import (
    TrainConfig,
    build_model,
    hyperparams_json,
    learn,
    resolve,
    setup_process,
)

__all__ = ["DEFAULT_STAGES", "PadItems", "Stage", "item_layout", "load_stages", "promote",
           "train_curriculum"]

log = logging.getLogger(__name__)

ROBOT_FEATURES = 6
_ITEM_WIDTH = {"ego": 13, "state": 8}


@dataclass(frozen=True)
class Stage:
    """One stage: an env, its kwargs and the most env steps it may take."""

    env_id: str
    max_timesteps: int
    env_kwargs: dict[str, Any] = field(default_factory=dict)


DEFAULT_STAGES = (
    Stage("ReloPush-Reach-v0", 300_000, {"obs_mode": "ego"}),
    Stage("ReloPush-Push1-v0", 2_000_000, {"obs_mode": "ego"}),
    Stage("ReloPush-Push2-v0", 3_000_000, {"obs_mode": "ego"}),
    Stage("ReloPush-m2-v0", 3_000_000, {"obs_mode": "ego", "max_episode_steps": 3000}),
    Stage("ReloPush-m3-v0", 3_000_000, {"obs_mode": "ego", "max_episode_steps": 3000}),
)


def promote(successes: list[bool], threshold: float = 0.8, window: int = 100) -> bool:
    """The rule: the last ``window`` episodes are there and ``>= threshold`` succeeded."""
    return len(successes) >= window and float(np.mean(successes[-window:])) >= threshold


def item_layout(env_id: str, obs_dim: int, obs_mode: str) -> tuple[int, int]:
    """``(n_items, item_width)`` of a flat observation (Reach: one item, its target)."""
    rest = obs_dim - ROBOT_FEATURES
    if "Reach" in env_id:
        return 1, rest
    width = _ITEM_WIDTH.get(obs_mode)
    if width is None or rest % width:
        raise ValueError(f"{env_id}: cannot split a {obs_dim}-vector of obs_mode {obs_mode!r} "
                         f"into robot + items (curricula need obs_mode 'ego' or 'state')")
    return rest // width, width


class PadItems(gym.ObservationWrapper):
    """Pad a flat robot + items observation to ``max_items`` slots of ``width + 1``."""

    def __init__(self, env: gym.Env, n_items: int, item_width: int, max_items: int,
                 width: int) -> None:
        super().__init__(env)
        if n_items > max_items or item_width > width:
            raise ValueError(f"{n_items} items of {item_width} do not fit {max_items} x {width}")
        self.n, self.w, self.max_items, self.width = n_items, item_width, max_items, width
        self.dim = ROBOT_FEATURES + max_items * (width + 1)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (self.dim,), np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """The padded vector."""
        out = np.zeros(self.dim, dtype=np.float32)
        out[:ROBOT_FEATURES] = observation[:ROBOT_FEATURES]
        items = np.asarray(observation[ROBOT_FEATURES:]).reshape(self.n, self.w)
        slots = out[ROBOT_FEATURES:].reshape(self.max_items, self.width + 1)
        slots[: self.n, : self.w] = items
        slots[: self.n, self.width] = 1.0
        return out


@dataclass(frozen=True)
class _Padding:
    """Picklable wrapper factory for one stage (SubprocVecEnv-safe)."""

    n_items: int
    item_width: int
    max_items: int
    width: int

    def __call__(self, env: gym.Env) -> gym.Env:
        return PadItems(env, self.n_items, self.item_width, self.max_items, self.width)


def _layouts(stages: tuple[Stage, ...]) -> list[tuple[int, int]]:
    out = []
    for s in stages:
        env = gym.make(s.env_id, **s.env_kwargs)
        dim = int(np.prod(env.observation_space.shape or (0,)))
        out.append(item_layout(s.env_id, dim, str(s.env_kwargs.get("obs_mode", "state"))))
        env.close()
    return out


def load_stages(path: str | Path) -> tuple[tuple[Stage, ...], float, int]:
    """Stages, threshold and window from a JSON file.

    Format: ``{"stages": [{"env_id", "max_timesteps", "env_kwargs"}], "threshold": 0.8,
    "window": 100}``.

    Raises:
        ValueError: Unreadable file or a stage without ``env_id``/``max_timesteps``.
    """
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        stages = tuple(Stage(str(s["env_id"]), int(s["max_timesteps"]),
                             dict(s.get("env_kwargs", {}))) for s in data["stages"])
    except (OSError, KeyError, TypeError, json.JSONDecodeError) as e:
        raise ValueError(f"curriculum file {path}: {e!r}") from None
    if not stages:
        raise ValueError(f"curriculum file {path}: no stages")
    return stages, float(data.get("threshold", 0.8)), int(data.get("window", 100))


def train_curriculum(cfg: TrainConfig, stages: tuple[Stage, ...] = DEFAULT_STAGES,
                     threshold: float = 0.8, window: int = 100) -> dict[str, Any]:
    """Train one model through ``stages`` into ``cfg.out``; returns the stage report.

    The hyperparameters are those of ``cfg.env_id`` (the target); each stage swaps the
    model's env (same ``n_envs``) and carries the observation normalisation over.
    ``curriculum.json`` records each stage's steps and whether it was promoted.
    """
    import relopush_gym  # noqa: F401

    run = Path(cfg.out)
    run.mkdir(parents=True, exist_ok=True)
    hp = resolve(cfg)
    write_json(run / "run.json", {"config": asdict(cfg), "hyperparams": hyperparams_json(hp),
                                  "curriculum": {"stages": [asdict(s) for s in stages],
                                                 "threshold": threshold, "window": window}})
    layouts = _layouts(stages)
    max_items = max(n for n, _ in layouts)
    width = max(w for _, w in layouts)
    setup_process(cfg)
    report: dict[str, Any] = {"threshold": threshold, "window": window,
                              "stages": [asdict(s) for s in stages], "results": []}
    model, clock, previous = None, RunClock(), None
    for i, (stage, (n, w)) in enumerate(zip(stages, layouts, strict=True)):
        venv = make_vec_env(stage.env_id, hp.n_envs, cfg.seed + 1000 * i, stage.env_kwargs,
                            cfg.vec, run / "monitor" / f"stage{i}", None,
                            wrapper=_Padding(n, w, max_items, width))
        if hp.normalize is not None:
            venv = VecNormalize(venv, **hp.normalize)
            if previous is not None:
                venv.obs_rms, venv.ret_rms = previous.obs_rms, previous.ret_rms
            previous = venv
        eval_env = make_vec_env(stage.env_id, 1, cfg.seed + 50_000 + i, stage.env_kwargs,
                                wrapper=_Padding(n, w, max_items, width))
        if hp.normalize is not None:
            eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
        if model is None:
            model = build_model(cfg, hp, venv, run)
        else:
            model.set_env(venv)
        model.ep_success_buffer = collections.deque(maxlen=window)  # this stage's episodes
        gate = PromotionCallback(lambda b: promote(b, threshold, window))
        start = model.num_timesteps
        stage_cfg = replace(cfg, env_id=stage.env_id, env_kwargs=stage.env_kwargs)
        learn(model, stage_cfg, hp, run, clock, eval_env, start + stage.max_timesteps,
               [gate], stage=f"{i}:{stage.env_id}")
        result = {"stage": i, "env_id": stage.env_id, "start": start,
                  "end": int(model.num_timesteps), "promoted": gate.promoted_at is not None,
                  "wall_s": clock.elapsed()}
        report["results"].append(result)
        write_json(run / "curriculum.json", report)
        log.info("stage %s", json.dumps(result))
        if gate.promoted_at is None:
            break
    return report
