args:
  env: impedance_envs/GripperGrasp-v0
  algo: cmaes
  seed: 2
  total_timesteps: 19200000
  n_envs: 256
  vectorization: auto
  hyperparams: null
  hp:
  - popsize=6
  - sigma0=0.2
  - fixed_objects=true
  - 'env_kwargs={reward_weights: {force: 0.0, impact: 0.0, centering: 0.0, chatter:
    0.0}}'
  - 'wrappers=[{observation_subset: {keep: [target_force]}}, {composite_penalty: {weight:
    1.0}}]'
  run_dir: /work/runs/s9/FT256_s2
  resume: null
  checkpoint_freq: 3840000
  keep_checkpoints: 2
  eval_freq: 0
  eval_episodes: 5
  eval_seed: 1000000
  curve_freq: 3840000
  curve_objects: 20
  curve_seed: 2000000
  torch_threads: 1
  progress_bar: false
  verbose: 1
hyperparams:
  n_timesteps: 16000000
  n_envs: 64
  policy: LinearPolicy
  normalize: false
  sigma0: 0.2
  policy_kwargs:
    with_bias: true
  popsize: 6
  init_action: tuned
  fixed_objects: true
  env_kwargs:
    reward_weights:
      force: 0.0
      impact: 0.0
      centering: 0.0
      chatter: 0.0
  wrappers:
  - observation_subset:
      keep:
      - target_force
  - composite_penalty:
      weight: 1.0
