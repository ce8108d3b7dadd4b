# PPO fine-tuning of an imitation policy: `relopush train --algo ppo --init BC.zip
# --critic-warmup N --config agents/rl/hyperparams/ppo_finetune.yml` (docs/rl.md). The
# network comes from --init (`policy` and `policy_kwargs` here are not used); observations
# stay raw (the imitation policy saw raw ones). Small steps: the start is already good.
default: &finetune
  policy: MlpPolicy
  n_timesteps: !!float 3e5
  n_envs: 8
  normalize: "{'norm_obs': False, 'norm_reward': True}"
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 1e-5
  clip_range: 0.05
  target_kl: 0.01
  ent_coef: 0.0

ReloPush-Push1-v0:
  <<: *finetune
  env_kwargs: {discount: 1.0}

ReloPush-m3-v0:
  <<: *finetune
  env_kwargs: {discount: 1.0, max_episode_steps: 3000}
