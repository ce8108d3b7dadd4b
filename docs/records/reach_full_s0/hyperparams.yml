ReloPush-Reach-v0:
  policy: MlpPolicy
  n_timesteps: !!float 1e6
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-0.5)"
  env_kwargs: {obs_mode: ego, discount: 1.0, yaw_weight: 0.5, precision_weight: 5.0, rest_weight: 2.0}
