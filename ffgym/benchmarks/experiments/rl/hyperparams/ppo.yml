# PPO for ffgym (rl-baselines3-zoo style: one block per env id).
# ffgym keys: tasks, interface, objective, action_map, env_kwargs (see docs/rl.md).
# PathTuning is a contextual bandit (one plant run per episode): gamma/GAE do not matter,
# small rollouts give many updates within a budget of ~1500 plant runs.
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
  n_steps: 64
  batch_size: 32
  n_epochs: 10
  gamma: 0.0
  gae_lambda: 1.0
  learning_rate: 0.001
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"

# ILC as RL: K = 5 trials of one path per episode, observing the previous trial's errors.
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
  n_steps: 100
  batch_size: 50
  n_epochs: 10
  gamma: 0.9
  gae_lambda: 0.95
  learning_rate: 0.001
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"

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
