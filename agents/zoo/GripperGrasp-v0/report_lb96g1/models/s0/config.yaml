args:
  env: impedance_envs/GripperGrasp-v0
  algo: cmaes
  seed: 0
  total_timesteps: 3400000
  n_envs: 96
  vectorization: auto
  hyperparams: null
  hp:
  - popsize=6
  - sigma0=0.2
  - fixed_objects=[20000005, 20000010, 20000012, 20000014, 20000019, 20000022, 20000023,
    20000032, 20000034, 20000035, 20000036, 20000037, 20000041, 20000044, 20000046,
    20000049, 20000052, 20000054, 20000061, 20000064, 20000066, 20000075, 20000076,
    20000077, 20000078, 20000084, 20000086, 20000087, 20000088, 20000092, 20000099,
    20000101, 20000102, 20000110, 20000113, 20000115, 20000118, 20000119, 20000121,
    20000124, 20000125, 20000133, 20000139, 20000140, 20000147, 20000148, 20000153,
    20000158, 20000159, 20000160, 20000162, 20000165, 20000167, 20000168, 20000171,
    20000172, 20000184, 20000187, 20000189, 20000191, 20000193, 20000195, 20000199,
    20000201, 20000203, 20000209, 20000210, 20000211, 20000212, 20000213, 20000215,
    20000216, 20000217, 20000218, 20000219, 20000220, 20000221, 20000222, 20000223,
    20000225, 20000229, 20000230, 20000231, 20000232, 20000234, 20000239, 20000240,
    20000258, 20000265, 20000266, 20000271, 20000272, 20000273, 20000275, 20000276,
    20000280]
  - elitist=true
  - init_action=null
  - 'policy_kwargs={with_bias: false}'
  - 'env_kwargs={reward_weights: {force: 0.0, impact: 0.0, centering: 0.0, chatter:
    0.0}}'
  - 'wrappers=[{action_offset: {action: tuned}}, {observation_peak: {sums: [[target_force]],
    scale: [0.01], above: [25.0], clip: [1.0]}}, {observation_subset: {keep: [20],
    offset: [1.0]}}, {composite_penalty: {weight: 1.0}}, {metric_hinge: {metric: first_impact_error,
    above: 0.0, weight: 1.0, cap: 10.0}}, {metric_hinge: {metric: grip_force_error,
    above: 0.0, weight: 1.0, cap: 40.0}}]'
  run_dir: /work/runs/s12/LBG1/grasp_lb96g1_s0
  resume: null
  checkpoint_freq: 1000000
  keep_checkpoints: 2
  eval_freq: 0
  eval_episodes: 5
  eval_seed: 1000000
  curve_freq: 1000000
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
  popsize: 6
  init_action: null
  fixed_objects:
  - 20000005
  - 20000010
  - 20000012
  - 20000014
  - 20000019
  - 20000022
  - 20000023
  - 20000032
  - 20000034
  - 20000035
  - 20000036
  - 20000037
  - 20000041
  - 20000044
  - 20000046
  - 20000049
  - 20000052
  - 20000054
  - 20000061
  - 20000064
  - 20000066
  - 20000075
  - 20000076
  - 20000077
  - 20000078
  - 20000084
  - 20000086
  - 20000087
  - 20000088
  - 20000092
  - 20000099
  - 20000101
  - 20000102
  - 20000110
  - 20000113
  - 20000115
  - 20000118
  - 20000119
  - 20000121
  - 20000124
  - 20000125
  - 20000133
  - 20000139
  - 20000140
  - 20000147
  - 20000148
  - 20000153
  - 20000158
  - 20000159
  - 20000160
  - 20000162
  - 20000165
  - 20000167
  - 20000168
  - 20000171
  - 20000172
  - 20000184
  - 20000187
  - 20000189
  - 20000191
  - 20000193
  - 20000195
  - 20000199
  - 20000201
  - 20000203
  - 20000209
  - 20000210
  - 20000211
  - 20000212
  - 20000213
  - 20000215
  - 20000216
  - 20000217
  - 20000218
  - 20000219
  - 20000220
  - 20000221
  - 20000222
  - 20000223
  - 20000225
  - 20000229
  - 20000230
  - 20000231
  - 20000232
  - 20000234
  - 20000239
  - 20000240
  - 20000258
  - 20000265
  - 20000266
  - 20000271
  - 20000272
  - 20000273
  - 20000275
  - 20000276
  - 20000280
  elitist: true
  env_kwargs:
    reward_weights:
      force: 0.0
      impact: 0.0
      centering: 0.0
      chatter: 0.0
  wrappers:
  - action_offset:
      action:
      - 0.9960338261564151
      - 0.60936491595073
      - -0.32433670387374847
      - -0.14621121373937754
      - 0.1761378854313769
  - observation_peak:
      sums:
      - - target_force
      scale:
      - 0.01
      above:
      - 25.0
      clip:
      - 1.0
  - observation_subset:
      keep:
      - 20
      offset:
      - 1.0
  - composite_penalty:
      weight: 1.0
  - metric_hinge:
      metric: first_impact_error
      above: 0.0
      weight: 1.0
      cap: 10.0
  - metric_hinge:
      metric: grip_force_error
      above: 0.0
      weight: 1.0
      cap: 40.0
pinned:
- 'wrappers[0].action_offset.action: tuned, pinned from impedance_envs/baselines/tuned/GripperGrasp-v0.json
  (its training_score 2.4079827815040526)'
