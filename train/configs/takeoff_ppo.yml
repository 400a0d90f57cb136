# PPO on skimmer/Takeoff-v1: an rl-zoo3 hyperparameter file (one section per env id).
#   python -m train.train --env skimmer/Takeoff-v1 --algo ppo  # -> runs/takeoff_ppo
#   python -m rl_zoo3.train --algo ppo --env skimmer/Takeoff-v1 --gym-packages skimmer \
#       -conf train/configs/takeoff_ppo.yml --seed 0 -f runs/zoo  # -> runs/zoo/ppo/
skimmer/Takeoff-v1:
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  n_envs: 32
  n_steps: 64              # 2048 transitions per update
  batch_size: 512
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
  callback:                       # start near full lift, no thrust (a random q in [0, 4] never takes off)
    - skimmer.sb3.ActionBiasInit:
        bias: [1.0, -1.0]
# Read by python -m train.train only (rl-zoo3 reads the section above; these are its --eval-freq,
# --eval-episodes, --save-freq and --num-threads).
train.train:
  eval_freq: 20000                # timesteps between evaluations
  n_eval_episodes: 200            # held-out seeds 1000000..1000199, the same at every evaluation
  checkpoint_freq: 100000
  threads: 2                      # native env worker threads
  torch_threads: 1
