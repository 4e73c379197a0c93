args:
  env: impedance_envs/GripperPosition-v0
  algo: cmaes
  seed: 2
  total_timesteps: 2500000
  n_envs: 128
  vectorization: auto
  hyperparams: null
  hp:
  - popsize=8
  - sigma0=0.1
  - fixed_objects=true
  - elitist=true
  - init_action=null
  - 'policy_kwargs={with_bias: false}'
  - 'wrappers=[{action_offset: {action: tuned}}, {observation_settled: {pairs: [[pos1,
    target1], [pos2, target2]], tolerance: 0.00314961, hold: 3}}, {observation_subset:
    {keep: [21]}}, {metric_hinge: {metric: final_position_error, above: 1.56e-6, weight:
    100000.0, cap: 1.0e-4}}]'
  run_dir: /work/runs/s12/SLH/position_sl128h_s2
  resume: null
  checkpoint_freq: 640000
  keep_checkpoints: 2
  eval_freq: 0
  eval_episodes: 5
  eval_seed: 1000000
  curve_freq: 640000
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
  sigma0: 0.1
  policy_kwargs:
    with_bias: false
  popsize: 8
  init_action: null
  fixed_objects: true
  elitist: true
  wrappers:
  - action_offset:
      action:
      - 0.9999662416767843
      - -0.3134608837671946
      - -0.28872154258185884
      - -0.001673586249741255
      - -0.1403305085211019
  - observation_settled:
      pairs:
      - - pos1
        - target1
      - - pos2
        - target2
      tolerance: 0.00314961
      hold: 3
  - observation_subset:
      keep:
      - 21
  - metric_hinge:
      metric: final_position_error
      above: 1.56e-06
      weight: 100000.0
      cap: 0.0001
pinned:
- 'wrappers[0].action_offset.action: tuned, pinned from impedance_envs/baselines/tuned/GripperPosition-v0.json
  (its training_score 1.0074605624925026)'
