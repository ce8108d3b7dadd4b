"""One training run, or the resumption of a stopped one.

Builds envs and model from zoo hyperparameters, learns with checkpoints, evaluations and
TensorBoard logs, and saves the final policy.

``torch.set_num_threads(1)`` by default: on the shared 2-core machine one thread was faster
for these small MLPs (docs/rl.md has the measurement).
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from agents.rl.algos import ALGO_NAMES, algo_class, is_off_policy, replay_buffer_class
from agents.rl.artifacts import PolicyFiles, read_json, save_policy, write_json
from agents.rl.callbacks import CheckpointCallback, LearningCurveCallback, RunClock
from agents.rl.envs import VEC_KINDS, load_normalization, make_vec_env
from agents.rl.hyperparams import Hyperparams, load_hyperparams
from agents.rl.warmstart import CriticWarmup, init_env_kwargs, warm_started_ppo

__all__ = ["EVAL_SEED_OFFSET", "TrainConfig", "TrainResult", "goal_obs_mode", "resume", "train"]

log = logging.getLogger(__name__)

#: The EvalCallback's env starts from seed ``seed + EVAL_SEED_OFFSET`` (apart from training).
EVAL_SEED_OFFSET = 50_000

_GOAL_MODES = {"state": "goal", "ego": "ego_goal", "goal": "goal", "ego_goal": "ego_goal"}


@dataclass(frozen=True)
class TrainConfig:
    """One run (JSON-able; stored as ``run.json``).

    Attributes:
        algo: ``ppo``, ``sac`` or ``tqc``.
        env_id: Registered env id (also the hyperparameter key).
        timesteps: Total env steps (None: the entry's ``n_timesteps``).
        out: Run directory.
        her: Use ``HerReplayBuffer`` and the goal-dict observation (off-policy only).
        seed: Seed of torch, numpy and the envs (env i: ``seed + i``).
        config: Hyperparameter YAML (None: the shipped file of ``algo``).
        n_envs: Override of the entry's ``n_envs``.
        vec: ``dummy`` or ``subproc``.
        env_kwargs: ``gym.make`` kwargs on top of the entry's.
        eval_freq: Env steps between evaluations (0: none).
        eval_episodes: Episodes per evaluation.
        checkpoint_freq: Env steps between checkpoints.
        threads: ``torch.set_num_threads``.
        progress_bar: Show SB3's progress bar.
        label: Method name for ``relopush compare`` (default: algo, ``+her``).
        init: Start from this saved PPO-format policy (a BC or DAgger zip, or a PPO
            model) instead of a fresh one (PPO only); its ``.json`` env kwargs apply.
        critic_warmup: Env steps during which only the value function learns (with
            ``init``; :class:`~agents.rl.warmstart.CriticWarmup`).
    """

    algo: str
    env_id: str
    out: str
    timesteps: int | None = None
    her: bool = False
    seed: int = 0
    config: str | None = None
    n_envs: int | None = None
    vec: str = "dummy"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    eval_freq: int = 20_000
    eval_episodes: int = 20
    checkpoint_freq: int = 50_000
    threads: int = 1
    progress_bar: bool = False
    label: str = ""
    init: str | None = None
    critic_warmup: int = 0

    def __post_init__(self) -> None:
        if self.algo not in ALGO_NAMES:
            raise ValueError(f"algo must be one of {ALGO_NAMES}, got {self.algo!r}")
        if self.her and not is_off_policy(self.algo):
            raise ValueError(f"--her needs an off-policy algo (sac, tqc), got {self.algo!r}")
        if self.vec not in VEC_KINDS:
            raise ValueError(f"vec must be one of {VEC_KINDS}, got {self.vec!r}")
        for name in ("timesteps", "n_envs", "threads", "eval_episodes", "checkpoint_freq"):
            value = getattr(self, name)
            if value is not None and value < 1:
                raise ValueError(f"{name} must be >= 1, got {value}")
        if self.eval_freq < 0:
            raise ValueError(f"eval_freq must be >= 0, got {self.eval_freq}")
        if self.init is not None and self.algo != "ppo":
            raise ValueError(f"--init starts PPO from a saved policy, not {self.algo!r}")
        if self.critic_warmup < 0 or (self.critic_warmup and self.init is None):
            raise ValueError(f"critic_warmup must be >= 0 and needs --init, got "
                             f"{self.critic_warmup}")


@dataclass(frozen=True)
class TrainResult:
    """What a run produced: the final policy, its step count and training wall-clock [s]."""

    model_path: Path
    num_timesteps: int
    wall_s: float


def goal_obs_mode(mode: str) -> str:
    """The goal-dict observation mode of ``mode`` (``ego`` -> ``ego_goal``) for HER."""
    return _GOAL_MODES.get(mode, "goal")


def resolve(cfg: TrainConfig) -> Hyperparams:
    """The hyperparameters of ``cfg``: its YAML entry, then HER and CLI overrides."""
    hp = load_hyperparams(cfg.algo, cfg.env_id, cfg.config)
    kwargs = dict(hp.algo_kwargs)
    env_kwargs = hp.env_kwargs | cfg.env_kwargs
    normalize = hp.normalize
    if cfg.init is not None:  # the start policy saw raw observations
        env_kwargs = hp.env_kwargs | init_env_kwargs(cfg.init) | cfg.env_kwargs
        normalize = None if normalize is None else normalize | {"norm_obs": False}
    policy = hp.policy
    if cfg.her:
        kwargs.setdefault("replay_buffer_class", "HerReplayBuffer")
        kwargs.setdefault("replay_buffer_kwargs", {"n_sampled_goal": 4,
                                                   "goal_selection_strategy": "future"})
        env_kwargs["obs_mode"] = goal_obs_mode(str(env_kwargs.get("obs_mode", "state")))
        policy = "MultiInputPolicy"
    if "replay_buffer_class" in kwargs:
        kwargs["replay_buffer_class"] = replay_buffer_class(kwargs["replay_buffer_class"])
    out = replace(hp, policy=policy, env_kwargs=env_kwargs, algo_kwargs=kwargs,
                  n_envs=cfg.n_envs or hp.n_envs, normalize=normalize)
    if cfg.her:
        _check_her_start(cfg.env_id, out)
    return out


def _check_her_start(env_id: str, hp: Hyperparams) -> None:
    """HER samples only finished episodes: one must end before the first gradient step.

    Raises:
        ValueError: ``learning_starts`` below ``n_envs x max_episode_steps`` (SB3 would
            fail at the first update, after the whole warm-up).
    """
    horizon = hp.env_kwargs.get("max_episode_steps") or gym.spec(env_id).max_episode_steps
    starts = int(hp.algo_kwargs.get("learning_starts", 100))
    if horizon is not None and starts < hp.n_envs * int(horizon):
        raise ValueError(f"--her on {env_id}: learning_starts {starts} < n_envs {hp.n_envs} x "
                         f"max_episode_steps {horizon}, so no episode has ended when learning "
                         "starts; raise learning_starts, or lower n_envs or max_episode_steps")


def _meta(cfg: TrainConfig, hp: Hyperparams) -> dict[str, Any]:
    return {"algo": cfg.algo, "env_id": cfg.env_id, "env_kwargs": hp.env_kwargs,
            "her": cfg.her, "seed": cfg.seed}


def hyperparams_json(hp: Hyperparams) -> dict[str, Any]:
    """``hp`` as JSON-able values (objects that JSON cannot hold become their ``repr``)."""
    d = asdict(hp)
    d["algo_kwargs"] = {k: (v if isinstance(v, int | float | str | bool | dict | list | tuple)
                            or v is None else repr(v)) for k, v in hp.algo_kwargs.items()}
    return d


def _envs(cfg: TrainConfig, hp: Hyperparams, run: Path, seed: int,
          norm_path: Path | None, session: str = "") -> tuple[VecEnv, VecEnv]:
    """Training and evaluation envs.

    Monitor CSVs of a resumed session go to their own ``monitor/<session>/`` (a Monitor
    truncates its file).
    """
    norm = None if norm_path is not None else hp.normalize
    train_env = make_vec_env(cfg.env_id, hp.n_envs, seed, hp.env_kwargs, cfg.vec,
                             run / "monitor" / session if session else run / "monitor", norm)
    eval_env = make_vec_env(cfg.env_id, 1, cfg.seed + EVAL_SEED_OFFSET, hp.env_kwargs)
    if norm_path is not None:
        train_env = load_normalization(norm_path, train_env, training=True)
    if isinstance(train_env, VecNormalize):
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                **{k: v for k, v in (hp.normalize or {}).items()
                                   if k in ("norm_obs", "norm_obs_keys", "clip_obs")})
    return train_env, eval_env


def _callbacks(cfg: TrainConfig, hp: Hyperparams, run: Path, clock: RunClock,
               eval_env: VecEnv, stage: str = "") -> list[BaseCallback]:
    meta = _meta(cfg, hp)
    n = hp.n_envs
    cbs: list[BaseCallback] = [CheckpointCallback(run / "checkpoints" / "latest.zip",
                                                  cfg.checkpoint_freq, clock, meta,
                                                  is_off_policy(cfg.algo))]
    if cfg.eval_freq > 0:
        cbs.append(LearningCurveCallback(eval_env, run, clock, meta, max(1, cfg.eval_freq // n),
                                         cfg.eval_episodes, stage, best_from=cfg.critic_warmup))
    return cbs


def learn(model: BaseAlgorithm, cfg: TrainConfig, hp: Hyperparams, run: Path,
          clock: RunClock, eval_env: VecEnv, total: int, extra: list[BaseCallback] | None = None,
          stage: str = "") -> TrainResult:
    """Train ``model`` to ``total`` steps with the run's callbacks (checkpoints, evaluations)."""
    cbs = _callbacks(cfg, hp, run, clock, eval_env, stage) + list(extra or [])
    if cfg.critic_warmup:
        cbs.append(CriticWarmup(cfg.critic_warmup))
    remaining = max(0, total - model.num_timesteps)
    if remaining:
        model.learn(remaining, callback=CallbackList(cbs), reset_num_timesteps=False,
                    tb_log_name=cfg.algo, progress_bar=cfg.progress_bar)
    ckpt = cbs[0]
    assert isinstance(ckpt, CheckpointCallback)
    ckpt.save()
    train_env = model.get_env()
    files = save_policy(model, train_env, run / "model.zip",
                        _meta(cfg, hp) | {"num_timesteps": int(model.num_timesteps)})
    eval_env.close()
    if train_env is not None:  # closes its Monitor files now, not whenever GC gets to them
        train_env.close()
    return TrainResult(files.model, int(model.num_timesteps), clock.elapsed())


def setup_process(cfg: TrainConfig) -> None:
    """Torch threads and the global seeds of a training process, from ``cfg``."""
    torch.set_num_threads(cfg.threads)
    set_random_seed(cfg.seed)


def build_model(cfg: TrainConfig, hp: Hyperparams, env: VecEnv, run: Path) -> BaseAlgorithm:
    """A fresh model of ``cfg.algo`` on ``env`` (or ``cfg.init``'s policy), logs in ``run/tb``."""
    if cfg.init is not None:
        return warm_started_ppo(cfg.init, env, cfg.seed, str(run / "tb"), hp.algo_kwargs)
    return algo_class(cfg.algo)(hp.policy, env, seed=cfg.seed, device="cpu",
                                tensorboard_log=str(run / "tb"), verbose=0, **hp.algo_kwargs)


def train(cfg: TrainConfig) -> TrainResult:
    """Train from scratch into ``cfg.out`` (which must not hold a run yet).

    Raises:
        FileExistsError: ``cfg.out`` already has a ``run.json`` (use :func:`resume`).
    """
    run = Path(cfg.out)
    if (run / "run.json").exists():
        raise FileExistsError(f"{run} already holds a run; resume it or pick another --out")
    hp = resolve(cfg)
    run.mkdir(parents=True, exist_ok=True)
    write_json(run / "run.json", {"config": asdict(cfg), "hyperparams": hyperparams_json(hp)})
    setup_process(cfg)
    train_env, eval_env = _envs(cfg, hp, run, cfg.seed, None)
    try:
        model = build_model(cfg, hp, train_env, run)
    except (ValueError, FileNotFoundError):  # e.g. an --init policy for another env
        train_env.close()
        eval_env.close()
        raise
    return learn(model, cfg, hp, run, RunClock(), eval_env, cfg.timesteps or hp.n_timesteps)


def resume(run_dir: str | Path, timesteps: int | None = None) -> TrainResult:
    """Continue the run in ``run_dir`` from its last checkpoint.

    It runs up to ``timesteps`` total (default: the run's own total). The step count, replay
    buffer, normalisation statistics and wall-clock continue; the envs restart from fresh
    seeds (``seed + steps``).

    Raises:
        FileNotFoundError: No ``run.json`` or no checkpoint in ``run_dir``.
    """
    run = Path(run_dir)
    if not (run / "run.json").is_file():
        raise FileNotFoundError(f"{run} holds no run (no run.json)")
    cfg = TrainConfig(**read_json(run / "run.json")["config"])
    if timesteps is not None:
        cfg = replace(cfg, timesteps=timesteps)
        write_json(run / "run.json", read_json(run / "run.json") | {"config": asdict(cfg)})
    ckpt = PolicyFiles(run / "checkpoints" / "latest.zip")
    if not ckpt.model.is_file():
        raise FileNotFoundError(f"{run} has no checkpoint ({ckpt.model})")
    state = read_json(run / "checkpoints" / "latest.state.json")
    hp = resolve(cfg)
    setup_process(cfg)
    norm = ckpt.normalization if ckpt.normalization.is_file() else None
    steps = int(state["num_timesteps"])
    train_env, eval_env = _envs(cfg, hp, run, cfg.seed + steps, norm, f"resume_{steps}")
    model = algo_class(cfg.algo).load(str(ckpt.model), env=train_env, device="cpu",
                                      tensorboard_log=str(run / "tb"))
    if ckpt.replay_buffer.is_file() and hasattr(model, "load_replay_buffer"):
        model.load_replay_buffer(str(ckpt.replay_buffer))
    log.info("resuming %s at %d steps", run, model.num_timesteps)
    return learn(model, cfg, hp, run, RunClock(float(state["wall_s"])), eval_env,
                  cfg.timesteps or hp.n_timesteps)
