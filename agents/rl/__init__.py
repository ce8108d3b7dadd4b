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
"""
