skimmer/Skim-v0:
  n_timesteps: 1000000.0
  policy: MlpPolicy
  n_envs: 32
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)
  normalize: dict(norm_obs=False, norm_reward=True)
  env_kwargs: {}
  action_bias_init:
  - 0.25
  - 1.0
  eval_freq: 40000
  n_eval_episodes: 100
  checkpoint_freq: 200000
  threads: 2
  torch_threads: 1
