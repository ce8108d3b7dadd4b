# PPO hyperparameters in rl-baselines3-zoo format, keyed by env id (read by agents.rl and by
# rl_zoo3). Budgets are what docs/rl.md reports; `relopush train --timesteps` overrides them.
# env discount 1.0: the env's shaping is then Phi(s') - Phi(s), which for the learner's
# gamma 0.99 is the policy-invariant shaping plus a per-step penalty (1 - gamma) |Phi|, a
# dense pull towards the goal (the invariant shaping alone gave PPO no lasting drive:
# 350k Push1 steps without touching the box; docs/rl.md).
default: &ppo-defaults
  policy: MlpPolicy
  n_timesteps: !!float 1e6
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), log_std_init=-0.5)"

# Reach from scratch (docs/rl.md): hand-set, not from a study; train it with
# `--curriculum reach-precision --stop-below 0.1`. [64, 64] networks and 512-step minibatches
# (the defaults' [256, 256] cost updates without a measured gain here); the env kwargs add the
# precision and rest potentials and a heading weight of 0.5 m per rad.
ReloPush-Reach-v0:
  <<: *ppo-defaults
  n_timesteps: !!float 2.5e6
  batch_size: 512
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-0.5)"
  env_kwargs: {obs_mode: ego, discount: 1.0, yaw_weight: 0.5, precision_weight: 5.0,
               rest_weight: 2.0}

ReloPush-Push1-v0:
  <<: *ppo-defaults
  n_timesteps: !!float 3e6
  env_kwargs: {obs_mode: ego, discount: 1.0}

ReloPush-Push2-v0:
  <<: *ppo-defaults
  n_timesteps: !!float 3e6
  env_kwargs: {obs_mode: ego, discount: 1.0}

ReloPush-m2-v0:
  <<: *ppo-defaults
  n_timesteps: !!float 3e6
  env_kwargs: {obs_mode: ego, discount: 1.0, max_episode_steps: 3000}

ReloPush-m3-v0:
  <<: *ppo-defaults
  n_timesteps: !!float 3e6
  env_kwargs: {obs_mode: ego, discount: 1.0, max_episode_steps: 3000}

# Until the Push ids exist: one random box in the full room (state observation).
ReloPush-Random-v0:
  <<: *ppo-defaults
  env_kwargs: {n_boxes: 1, max_episode_steps: 600}
