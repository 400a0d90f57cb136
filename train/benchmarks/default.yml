# The full benchmark suite: python -m train.benchmark --suite train/benchmarks/default.yml
# Every level × algorithm × seed is one independent training run (train.train.train), evaluated on
# eval_episodes held-out episodes (seeds 2 000 000+, train.evaluate). Hyperparameters are per
# algorithm and task, shared by every level of the task (no per-level tuning): the task's config in
# train/configs/ where there is one, plus the overrides below. What differs between the two tasks is
# what the task configs already set: the initial mean action (ActionBiasInit: near full lift on
# Takeoff, the best constant on Skim), PPO's rollout length and the budget.
name: default
description: all 15 env ids (2 tasks, 13 levels); PPO, SAC, TD3 everywhere, RecurrentPPO on the partial-observation levels
levels: all
seeds: 5
seeds_per_level:
  skimmer/Takeoff-v1: 10
  skimmer/Skim-v1: 10
budget:                  # env steps per run (per task), the same for every algorithm (issue 22)
  takeoff: 100000
  skim: 200000
eval_episodes: 1000
algorithms:
  ppo:
    algo: ppo
    config: train/configs/{task}_ppo.yml
  sac:
    algo: sac
    config: train/configs/{task}_sac.yml
    cost_per_step: 5.0
  td3:
    algo: td3
    cost_per_step: 4.0
    hyperparameters:
      policy: MlpPolicy
      n_envs: 16
      buffer_size: 200000
      learning_starts: 2000
      batch_size: 256
      train_freq: 1
      gradient_steps: 2
      gamma: 0.99
      tau: 0.005
      learning_rate: !!float 1e-3
      policy_delay: 2
      target_policy_noise: 0.2
      policy_kwargs: "dict(net_arch=[64, 64])"
      normalize: "dict(norm_obs=False, norm_reward=True)"
      env_kwargs: {}
      eval_freq: 10000
      n_eval_episodes: 100
      takeoff:
        n_eval_episodes: 200
        callback:
          - train.train.ActionBiasInit: {bias: [0.95, -0.95]}
          - train.benchmark.run.GaussianActionNoise: {sigma: 0.1}
      skim:
        eval_freq: 20000
        callback:
          - train.train.ActionBiasInit: {bias: [0.25, 0.95]}
          - train.benchmark.run.GaussianActionNoise: {sigma: 0.1}
  recurrent_ppo:
    algo: recurrent_ppo
    tuned_as: ppo          # PPO's search winners, where the suite names a tuned file
    levels: [skimmer/Takeoff-Partial-v1, skimmer/Skim-Partial-v1]
    config: train/configs/{task}_ppo.yml
    cost_per_step: 3.0
    hyperparameters:
      policy: MlpLstmPolicy
      policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0, lstm_hidden_size=64)"
references:
  names: [random, constant, feedback, planner]
  episodes:
    baselines: 1000        # the same held-out episodes as the runs
    planner: {takeoff: 20, skim: 4}   # the first of them (the planner costs ~0.1 s per decision)
planner:                 # skimmer.tools.planner.Planner's settings, per task, then per level
  takeoff: {horizon: 8, samples: 128, iters: 3, elites: 16}
  skim: {horizon: 16, samples: 256, iters: 3, elites: 16, risk: min}
  # 4 noise draws per candidate on these (actuation noise, ripples, observation noise): 64 x 4 envs
  skimmer/Skim-Shaky-v1: {samples: 64, elites: 8}
  skimmer/Skim-Ripples-v1: {samples: 64, elites: 8}
  skimmer/Skim-Noisy-v1: {samples: 64, elites: 8}
