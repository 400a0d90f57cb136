# SAC on skimmer/Skim-v1: an rl-zoo3 hyperparameter file (one section per env id).
#   python -m train.train --env skimmer/Skim-v1 --algo sac  # -> runs/skim_sac
#   python -m rl_zoo3.train --algo sac --env skimmer/Skim-v1 --gym-packages skimmer \
#       -conf train/configs/skim_sac.yml --seed 0 -f runs/zoo  # -> runs/zoo/sac/
skimmer/Skim-v1:
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  n_envs: 16
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1            # one gradient step per vector step (16 transitions)
  gradient_steps: 2
  gamma: 0.99
  tau: 0.01
  learning_rate: !!float 1e-3
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
  normalize: "dict(norm_obs=False, norm_reward=True)"
  env_kwargs: {}
  callback:                       # start at the best constant action, q = 2.5, p = 2
    - skimmer.sb3.ActionBiasInit:
        bias: [0.25, 1.0]
# Read by python -m train.train only (rl-zoo3 reads the section above; these are its --eval-freq,
# --eval-episodes, --save-freq and --num-threads).
train.train:
  eval_freq: 20000
  n_eval_episodes: 100
  checkpoint_freq: 100000
  threads: 2
  torch_threads: 1
