# The reduced suite that was actually run for docs/benchmark.md (results/benchmark/): the default
# suite's hyperparameters, budgets and references on every level, with fewer runs: on the two default
# levels PPO, SAC and TD3 x 10 seeds (as the full suite); PPO x 3 seeds on the other Takeoff levels and
# x 2 on the other Skim levels; RecurrentPPO x 3 seeds on Takeoff-Partial. The full suite is default.yml.
name: reduced
description: PPO, SAC, TD3 x 10 seeds on Takeoff-v1 and Skim-v1; PPO x 3 on the Takeoff variants, x 2 on the Skim variants; RecurrentPPO x 3 on Takeoff-Partial
levels: all
seeds: 3
seeds_per_level:
  skimmer/Takeoff-v1: 10
  skimmer/Skim-v1: 10
  skimmer/Skim-Random-v1: 2
  skimmer/Skim-Noisy-v1: 2
  skimmer/Skim-Partial-v1: 2
  skimmer/Skim-Shaky-v1: 2
  skimmer/Skim-Ripples-v1: 2
budget:                  # env steps per run (per task), the same for every algorithm (the default suite's)
  takeoff: 100000
  skim: 200000
eval_episodes: 1000
algorithms:
  ppo:
    algo: ppo
    config: train/configs/{task}_ppo.yml
  sac:
    algo: sac
    levels: [skimmer/Takeoff-v1, skimmer/Skim-v1]
    config: train/configs/{task}_sac.yml
    cost_per_step: 5.0
  td3:
    algo: td3
    levels: [skimmer/Takeoff-v1, skimmer/Skim-v1]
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
  recurrent_ppo:              # the default suite's, on Takeoff-Partial only (about 3.5 min per run here)
    algo: recurrent_ppo
    levels: [skimmer/Takeoff-Partial-v1]
    config: train/configs/{task}_ppo.yml
    cost_per_step: 3.0
    hyperparameters:
      policy: MlpLstmPolicy
      policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0, lstm_hidden_size=64)"
references:
  names: [random, constant, feedback, planner]
  episodes:
    baselines: 1000
    planner: {takeoff: 20, skim: 4}
planner:                 # skimmer.tools.planner.Planner's settings, per task, then per level
  takeoff: {horizon: 8, samples: 128, iters: 3, elites: 16}
  skim: {horizon: 16, samples: 256, iters: 3, elites: 16, risk: min}
  # 4 noise draws per candidate on these (actuation noise, ripples, observation noise): 64 x 4 envs
  skimmer/Skim-Shaky-v1: {samples: 64, elites: 8}
  skimmer/Skim-Ripples-v1: {samples: 64, elites: 8}
  skimmer/Skim-Noisy-v1: {samples: 64, elites: 8}
