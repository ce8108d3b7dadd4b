"""RL baselines with Stable-Baselines3.

Env factory, zoo-format hyperparameters, training (PPO, SAC, TQC, optionally with HER),
checkpoints and resume, curricula.

Modules:
    envs: vectorised, monitored, optionally normalised envs for SB3.
    hyperparams: rl-baselines3-zoo YAML files (``hyperparams/{ppo,sac,tqc}.yml``).
    algos: the algorithm registry (PPO, SAC from SB3; TQC from sb3-contrib).
    callbacks: atomic checkpoints (model, replay buffer, normalisation), a learning-curve
        log with wall-clock time, the curriculum's promotion check.
    train: ``TrainConfig`` and ``train`` (one run, or one curriculum stage after another).
    curriculum: stages and the promotion rule.
    artifacts: the files a run writes and how a model is saved beside its metadata.

The main names are exported lazily (torch and SB3 load on first use).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from relopush_gym.lazy import lazy_exports

if TYPE_CHECKING:
    from agents.rl.curriculum import train_curriculum
    from agents.rl.envs import make_vec_env
    from agents.rl.hyperparams import Hyperparams, load_hyperparams
    from agents.rl.train import TrainConfig, resume, train

_EXPORTS = {
    "TrainConfig": "agents.rl.train",
    "train": "agents.rl.train",
    "resume": "agents.rl.train",
    "train_curriculum": "agents.rl.curriculum",
    "Hyperparams": "agents.rl.hyperparams",
    "load_hyperparams": "agents.rl.hyperparams",
    "make_vec_env": "agents.rl.envs",
}
__all__ = [
    "Hyperparams", "TrainConfig", "load_hyperparams", "make_vec_env", "resume", "train",
    "train_curriculum",
]

__getattr__ = lazy_exports(__name__, _EXPORTS)
