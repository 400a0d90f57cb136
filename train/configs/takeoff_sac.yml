# SAC on skimmer/Takeoff-v1 (optional; PPO is the default for this task): an rl-zoo3 hyperparameter
# file (one section per env id).
#   python -m train.train --env skimmer/Takeoff-v1 --algo sac  # -> runs/takeoff_sac
#   python -m rl_zoo3.train --algo sac --env skimmer/Takeoff-v1 --gym-packages skimmer \
#       -conf train/configs/takeoff_sac.yml --seed 0 -f runs/zoo  # -> runs/zoo/sac/
skimmer/Takeoff-v1:
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_envs: 16
  buffer_size: 100000
  learning_starts: 2000
  batch_size: 256
  train_freq: 1
  gradient_steps: 2
  gamma: 0.99
  tau: 0.01
  learning_rate: !!float 1e-3
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
  normalize: "dict(norm_obs=False, norm_reward=True)"
  env_kwargs: {}
  callback:                       # near full lift, no thrust (tanh-squashed: atanh is applied)
    - skimmer.sb3.ActionBiasInit:
        bias: [0.95, -0.95]
# Read by python -m train.train only (rl-zoo3 reads the section above; these are its --eval-freq,
# --eval-episodes, --save-freq and --num-threads).
train.train:
  eval_freq: 10000
  n_eval_episodes: 200
  checkpoint_freq: 50000
  threads: 2
  torch_threads: 1
