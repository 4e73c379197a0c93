args:
  env: impedance_envs/GripperTransport-v0
  algo: cmaes
  seed: 1
  total_timesteps: 24576000
  n_envs: 256
  vectorization: auto
  hyperparams: null
  hp:
  - popsize=8
  - sigma0=0.2
  - fixed_objects=true
  - init_action=null
  - 'policy_kwargs={with_bias: false}'
  - 'env_kwargs={reward_weights: {force: 0.0, overshoot: 0.0, centering: 0.0, chatter:
    0.0}}'
  - 'wrappers=[{action_offset: {action: tuned}}, {observation_peak: {sums: [[ia1,
    ia2]], scale: [0.0908], over: [target_force], above: [25.0], clip: [5.0]}}, {observation_subset:
    {keep: [20]}}, {metric_hinge: {metric: grip_force_std, above: 0.0, weight: 1.0,
    cap: 40.0}}, {metric_hinge: {metric: grip_force_error, above: 0.0, weight: 1.0,
    cap: 40.0}}, {metric_hinge: {metric: centering_error, above: 0.0, weight: 500.0,
    cap: 0.03175}}]'
  run_dir: /work/runs/s10/LSR256_s1
  resume: /work/runs/s10/LSR256_s1
  checkpoint_freq: 3072000
  keep_checkpoints: 2
  eval_freq: 0
  eval_episodes: 5
  eval_seed: 1000000
  curve_freq: 3072000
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
    with_bias: false
  popsize: 8
  init_action: null
  fixed_objects: true
  env_kwargs:
    reward_weights:
      force: 0.0
      overshoot: 0.0
      centering: 0.0
      chatter: 0.0
  wrappers:
  - action_offset:
      action:
      - 0.9591096317137618
      - 0.9577707811342066
      - -0.0003825523758790583
      - 0.972385209166535
      - 0.7472893440942304
  - observation_peak:
      sums:
      - - ia1
        - ia2
      scale:
      - 0.0908
      over:
      - target_force
      above:
      - 25.0
      clip:
      - 5.0
  - observation_subset:
      keep:
      - 20
  - metric_hinge:
      metric: grip_force_std
      above: 0.0
      weight: 1.0
      cap: 40.0
  - metric_hinge:
      metric: grip_force_error
      above: 0.0
      weight: 1.0
      cap: 40.0
  - metric_hinge:
      metric: centering_error
      above: 0.0
      weight: 500.0
      cap: 0.03175
pinned:
- 'wrappers[0].action_offset.action: tuned, pinned from impedance_envs/baselines/tuned/GripperTransport-v0.json
  (its training_score 2.691655515556208); pinned in the zoo copy after training (2026-12-17),
  the file unchanged since c4c9671, before this run'
