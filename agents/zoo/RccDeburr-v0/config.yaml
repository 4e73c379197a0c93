args:
  env: impedance_envs/RccDeburr-v0
  algo: cmaes
  seed: 0
  total_timesteps: 3100000
  n_envs: 128
  vectorization: auto
  hyperparams: null
  hp:
  - 'env_kwargs={frame_skip: 10}'
  - init_action=null
  - init_parameters=[0.33265939354896545, 0.35919517278671265, -0.8194276690483093,
    -0.6777012944221497, 0.249844029545784, -0.011599743738770485, -0.23464594781398773,
    -0.04376218095421791, -0.10153355449438095, -0.2145145982503891, -1.626163125038147,
    1.2491271495819092]
  - popsize=8
  - sigma0=0.05
  - fixed_objects=true
  - elitist=true
  - 'wrappers=[{observation_subset: {keep: [1, 4, 5], offset: [0.024, 0.837, 0.832]}},
    {composite_penalty: {weight: 1.0}}, {metric_hinge: {metric: peak_normal_force,
    above: 1.124, weight: 2.0}}]'
  run_dir: /work/runs/s12/M/deburrM_s0
  resume: null
  checkpoint_freq: 768000
  keep_checkpoints: 2
  eval_freq: 0
  eval_episodes: 5
  eval_seed: 1000000
  curve_freq: 768000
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
  sigma0: 0.05
  policy_kwargs:
    with_bias: true
  env_kwargs:
    frame_skip: 10
  init_action: null
  init_parameters:
  - 0.33265939354896545
  - 0.35919517278671265
  - -0.8194276690483093
  - -0.6777012944221497
  - 0.249844029545784
  - -0.011599743738770485
  - -0.23464594781398773
  - -0.04376218095421791
  - -0.10153355449438095
  - -0.2145145982503891
  - -1.626163125038147
  - 1.2491271495819092
  popsize: 8
  fixed_objects: true
  elitist: true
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
  - metric_hinge:
      metric: peak_normal_force
      above: 1.124
      weight: 2.0
