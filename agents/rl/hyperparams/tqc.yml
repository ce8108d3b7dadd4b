# TQC (sb3-contrib) hyperparameters in rl-baselines3-zoo format, keyed by env id (read by
# agents.rl and by
# rl_zoo3). `relopush train --her` switches to HerReplayBuffer and the goal-dict observation
# (ego -> ego_goal).
# env discount 1.0: the env's shaping is then Phi(s') - Phi(s), which for the learner's
# gamma 0.99 is the policy-invariant shaping plus a per-step penalty (1 - gamma) |Phi|, a
# dense pull towards the goal (the invariant shaping alone gave PPO no lasting drive:
# 350k Push1 steps without touching the box; docs/rl.md).
default: &tqc-defaults
  policy: MlpPolicy
  n_timesteps: !!float 3e5
  n_envs: 1
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2)"

ReloPush-Reach-v0:
  <<: *tqc-defaults
  env_kwargs: {obs_mode: ego, discount: 1.0}

ReloPush-Push1-v0:
  <<: *tqc-defaults
  env_kwargs: {obs_mode: ego, discount: 1.0}

ReloPush-Push2-v0:
  <<: *tqc-defaults
  env_kwargs: {obs_mode: ego, discount: 1.0}

ReloPush-m2-v0:
  <<: *tqc-defaults
  # 1000-step (100 s) episodes: --her samples only finished episodes, so one must end within
  # learning_starts (5000) env steps over 4 envs; the expert needs about 50 s here.
  env_kwargs: {obs_mode: ego, discount: 1.0, max_episode_steps: 1000}

ReloPush-m3-v0:
  <<: *tqc-defaults
  # 1000-step (100 s) episodes: --her samples only finished episodes, so one must end within
  # learning_starts (5000) env steps over 4 envs; the expert needs about 50 s here.
  env_kwargs: {obs_mode: ego, discount: 1.0, max_episode_steps: 1000}

ReloPush-Random-v0:
  <<: *tqc-defaults
  env_kwargs: {n_boxes: 1, max_episode_steps: 600}
