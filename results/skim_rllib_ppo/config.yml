skimmer/Skim-v0:
  n_timesteps: 1000000.0
  num_env_runners: 1
  num_envs_per_env_runner: 32
  rollout_fragment_length: auto
  threads: 2
  num_learners: 0
  torch_threads: 1
  train_batch_size_per_learner: 4096
  minibatch_size: 1024
  num_epochs: 10
  lr: 0.0003
  gamma: 0.99
  lambda_: 0.95
  clip_param: 0.2
  use_kl_loss: false
  entropy_coeff: 0.0
  grad_clip: 0.5
  vf_clip_param: 1000.0
  model:
    fcnet_hiddens:
    - 64
    - 64
    fcnet_activation: tanh
    vf_share_layers: false
  env_kwargs: {}
  action_bias_init:
  - 0.25
  - 1.0
  log_std_init: -1.0
  eval_freq: 40000
  n_eval_episodes: 100
