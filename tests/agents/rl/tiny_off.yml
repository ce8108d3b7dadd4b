# Tiny off-policy hyperparameters (SAC, TQC; with --her too) for the fast CI tests.
ReloPush-Random-v0:
  policy: MlpPolicy
  n_timesteps: 200
  n_envs: 1
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs: {n_boxes: 1, max_episode_steps: 40}
  buffer_size: 2000
  learning_starts: 50
  batch_size: 32
  policy_kwargs: "dict(net_arch=[16, 16])"
