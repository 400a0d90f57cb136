skimmer/Skim-v0:
  n_timesteps: 200000.0
  policy: MlpPolicy
  n_envs: 16
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 2
  gamma: 0.99
  tau: 0.01
  learning_rate: 0.001
  ent_coef: auto
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.0)
  normalize: dict(norm_obs=False, norm_reward=True)
  env_kwargs: {}
  action_bias_init:
  - 0.25
  - 1.0
  eval_freq: 20000
  n_eval_episodes: 100
  checkpoint_freq: 100000
  threads: 2
  torch_threads: 1
