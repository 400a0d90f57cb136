# PPO on skimmer/Skim-v1: an rl-zoo3 hyperparameter file (one section per env id).
#   python -m train.train --env skimmer/Skim-v1 --algo ppo  # -> runs/skim_ppo
#   python -m rl_zoo3.train --algo ppo --env skimmer/Skim-v1 --gym-packages skimmer \
#       -conf train/configs/skim_ppo.yml --seed 0 -f runs/zoo  # -> runs/zoo/ppo/
skimmer/Skim-v1:
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_envs: 32
  n_steps: 128             # 4096 transitions per update
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
  normalize: "dict(norm_obs=False, norm_reward=True)"
  env_kwargs: {}
  callback:                       # start at the best constant action, q = 2.5, p = 2
    - skimmer.sb3.ActionBiasInit:
        bias: [0.25, 1.0]
# Read by python -m train.train only (rl-zoo3 reads the section above; these are its --eval-freq,
# --eval-episodes, --save-freq and --num-threads).
train.train:
  eval_freq: 40000
  n_eval_episodes: 100            # held-out seeds 1000000..1000099
  checkpoint_freq: 200000
  threads: 2
  torch_threads: 1
