# TD3 for ffgym (rl-baselines3-zoo style). See ppo.yml for the ffgym keys.
ffgym/PathTuning-v1: &universal
  n_timesteps: 1500
  policy: MlpPolicy
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  tasks: [train-set]
  robot: kr6  # the generalization suite's robot (its training path's, lange-path2)
  interface: velocity
  objective: rmse
  action_map: {parametrization: vff-poly, entries: [u2], scale: 0.3}
  learning_starts: 100
  buffer_size: 20000
  batch_size: 64
  train_freq: 1
  gradient_steps: 1
  gamma: 0.0
  learning_rate: 0.001
  noise_type: normal
  noise_std: 0.2
  policy_kwargs: "dict(net_arch=[64, 64])"

ffgym/PathTuningILC-v1: &update_law
  n_timesteps: 1000
  policy: MlpPolicy
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  tasks: [train-set]
  robot: kr6  # the generalization suite's robot (its training path's, lange-path2)
  interface: velocity
  objective: rmse
  action_map: {parametrization: vff-poly, entries: [u2], scale: 0.3}
  env_kwargs: {n_trials: 5, n_profile: 8}
  learning_starts: 100
  buffer_size: 20000
  batch_size: 64
  train_freq: 1
  gradient_steps: 1
  gamma: 0.9
  learning_rate: 0.001
  noise_type: normal
  noise_std: 0.2
  policy_kwargs: "dict(net_arch=[64, 64])"

# the -v0 ids (reward of the true motion): the same settings on the robot they were used with
ffgym/PathTuning-v0:
  <<: *universal
  robot: ffr14
ffgym/PathTuningILC-v0:
  <<: *update_law
  robot: ffr14
# the -v2 ids (the first paper's paths on their Table-4 profile; the same envs for an explicit
# task list such as the train-set): the -v1 settings
ffgym/PathTuning-v2:
  <<: *universal
ffgym/PathTuningILC-v2:
  <<: *update_law
# the -v3 ids (the first paper's paths as calibrated in ffgym 0.5; the same envs for an explicit
# task list): the -v1 settings
ffgym/PathTuning-v3:
  <<: *universal
ffgym/PathTuningILC-v3:
  <<: *update_law
