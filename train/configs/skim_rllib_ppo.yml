# RLlib PPO on skimmer/Skim-v1 (same layout as the SB3 configs: one section per env id).
# Default run: python -m train.rllib_train --env skimmer/Skim-v1  (-> results/skim_rllib_ppo)
# The PPO settings mirror train/configs/skim_ppo.yml (4096 transitions per update, minibatches of
# 1024, 10 epochs, rewards normalised as VecNormalize does, start at the best constant action q = 2.5, p = 2).
skimmer/Skim-v1:
  n_timesteps: !!float 1e6
  num_env_runners: 1
  num_envs_per_env_runner: 32
  rollout_fragment_length: auto     # 128 with one runner of 32 envs
  threads: 2
  num_learners: 0
  torch_threads: 1
  train_batch_size_per_learner: 4096
  minibatch_size: 1024
  num_epochs: 10
  lr: !!float 3e-4
  gamma: 0.99
  lambda_: 0.95
  clip_param: 0.2
  use_kl_loss: false
  entropy_coeff: 0.0
  grad_clip: 0.5
  vf_clip_param: 1000.0
  normalize_reward: true            # as skim_ppo.yml's VecNormalize(norm_reward=True)
  model:
    fcnet_hiddens: [64, 64]
    fcnet_activation: tanh
    vf_share_layers: false
  env_kwargs: {}
  action_bias_init: [0.25, 1.0]
  log_std_init: -1.0
  eval_freq: 40000
  n_eval_episodes: 100
