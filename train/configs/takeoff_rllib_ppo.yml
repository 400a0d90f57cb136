# RLlib PPO on skimmer/Takeoff-v1 (same layout as the SB3 configs: one section per env id).
# Default run: python -m train.rllib_train --env skimmer/Takeoff-v1  (-> results/takeoff_rllib_ppo)
# The PPO settings mirror train/configs/takeoff_ppo.yml (2048 transitions per update, 4 minibatches
# of 512, 10 epochs, two 64-unit tanh layers for pi and vf, rewards normalised as VecNormalize
# does, start near full lift, no thrust).
skimmer/Takeoff-v1:
  n_timesteps: !!float 3e5
  # env runners: each one steps one native batch of num_envs_per_env_runner envs in Rust
  num_env_runners: 1
  num_envs_per_env_runner: 32
  rollout_fragment_length: auto     # = batch / (runners x envs): 64 with one runner of 32 envs
  threads: 2                        # native worker threads per env runner
  # learner (num_learners: 0 = one learner in the driver process)
  num_learners: 0
  torch_threads: 1
  train_batch_size_per_learner: 2048
  minibatch_size: 512
  num_epochs: 10
  lr: !!float 3e-4
  gamma: 0.99
  lambda_: 0.95
  clip_param: 0.2
  use_kl_loss: false
  entropy_coeff: 0.0
  grad_clip: 0.5
  vf_clip_param: 1000.0             # no clipping of the value loss (as SB3's PPO)
  # rewards scaled as SB3's VecNormalize(norm_obs=False, norm_reward=True) scales them in
  # takeoff_ppo.yml: divided by the running std of the discounted return, clipped to +-10
  normalize_reward: true
  model:
    fcnet_hiddens: [64, 64]
    fcnet_activation: tanh
    vf_share_layers: false
  env_kwargs: {}
  action_bias_init: [1.0, -1.0]     # a random q in [0, 4] never takes off by chance
  log_std_init: -1.0
  eval_freq: 20000
  n_eval_episodes: 200              # held-out seeds 1000000..1000199, the same at every evaluation
