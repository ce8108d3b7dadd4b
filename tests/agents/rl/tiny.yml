# Tiny hyperparameters for the fast CI tests (one random box, 40-step episodes).
ReloPush-Random-v0:
  policy: MlpPolicy
  n_timesteps: 256
  n_envs: 2
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs: {n_boxes: 1, max_episode_steps: 40}
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  policy_kwargs: "dict(net_arch=[16, 16])"

ReloPush-Reach-v0:
  policy: MlpPolicy
  n_timesteps: 256
  n_envs: 2
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs: {obs_mode: ego, max_episode_steps: 20, precision_weight: 1.0, rest_weight: 1.0}
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  policy_kwargs: "dict(net_arch=[16, 16])"
