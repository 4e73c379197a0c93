args:
  env: impedance_envs/RccDeburr-v0
  algo: cmaes
  seed: 0
  total_timesteps: 7000000
  n_envs: 64
  vectorization: auto
  hyperparams: null
  hp:
  - 'env_kwargs={frame_skip: 10}'
  - init_action=tuned
  - popsize=10
  - sigma0=0.2
  - fixed_objects=true
  - 'wrappers=[{observation_subset: {keep: [1, 4, 5], offset: [0.024, 0.837, 0.832]}},
    {composite_penalty: {weight: 1.0}}]'
  run_dir: /work/runs/s7/deburrK_s0
  resume: null
  checkpoint_freq: 1400000
  keep_checkpoints: 2
  eval_freq: 0
  eval_episodes: 5
  eval_seed: 1000000
  curve_freq: 1400000
  curve_objects: 20
  curve_seed: 7000000
  torch_threads: 1
  progress_bar: false
  verbose: 1
hyperparams:
  n_timesteps: 1000000
  n_envs: 1
  policy: LinearPolicy
  normalize: false
  sigma0: 0.2
  policy_kwargs:
    with_bias: true
  env_kwargs:
    frame_skip: 10
  init_action: tuned
  popsize: 10
  fixed_objects: true
  wrappers:
  - observation_subset:
      keep:
      - 1
      - 4
      - 5
      offset:
      - 0.024
      - 0.837
      - 0.832
  - composite_penalty:
      weight: 1.0
