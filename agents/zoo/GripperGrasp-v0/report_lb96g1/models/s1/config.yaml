args:
  env: impedance_envs/GripperGrasp-v0
  algo: cmaes
  seed: 1
  total_timesteps: 3400000
  n_envs: 96
  vectorization: auto
  hyperparams: null
  hp:
  - popsize=6
  - sigma0=0.2
  - fixed_objects=[20000289, 20000290, 20000291, 20000293, 20000295, 20000296, 20000297,
    20000298, 20000300, 20000301, 20000303, 20000308, 20000309, 20000315, 20000319,
    20000320, 20000323, 20000324, 20000329, 20000333, 20000334, 20000335, 20000337,
    20000339, 20000340, 20000342, 20000343, 20000346, 20000350, 20000351, 20000352,
    20000354, 20000357, 20000359, 20000360, 20000366, 20000367, 20000374, 20000375,
    20000376, 20000381, 20000385, 20000387, 20000392, 20000395, 20000400, 20000407,
    20000409, 20000410, 20000414, 20000417, 20000419, 20000420, 20000423, 20000425,
    20000430, 20000432, 20000434, 20000435, 20000441, 20000449, 20000454, 20000460,
    20000462, 20000464, 20000467, 20000468, 20000470, 20000473, 20000479, 20000480,
    20000484, 20000486, 20000489, 20000494, 20000498, 20000499, 20000500, 20000502,
    20000503, 20000507, 20000508, 20000511, 20000519, 20000527, 20000530, 20000531,
    20000532, 20000534, 20000540, 20000544, 20000557, 20000568, 20000572, 20000573,
    20000577]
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
  run_dir: /work/runs/s12/LBG1/grasp_lb96g1_s1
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
  - 20000289
  - 20000290
  - 20000291
  - 20000293
  - 20000295
  - 20000296
  - 20000297
  - 20000298
  - 20000300
  - 20000301
  - 20000303
  - 20000308
  - 20000309
  - 20000315
  - 20000319
  - 20000320
  - 20000323
  - 20000324
  - 20000329
  - 20000333
  - 20000334
  - 20000335
  - 20000337
  - 20000339
  - 20000340
  - 20000342
  - 20000343
  - 20000346
  - 20000350
  - 20000351
  - 20000352
  - 20000354
  - 20000357
  - 20000359
  - 20000360
  - 20000366
  - 20000367
  - 20000374
  - 20000375
  - 20000376
  - 20000381
  - 20000385
  - 20000387
  - 20000392
  - 20000395
  - 20000400
  - 20000407
  - 20000409
  - 20000410
  - 20000414
  - 20000417
  - 20000419
  - 20000420
  - 20000423
  - 20000425
  - 20000430
  - 20000432
  - 20000434
  - 20000435
  - 20000441
  - 20000449
  - 20000454
  - 20000460
  - 20000462
  - 20000464
  - 20000467
  - 20000468
  - 20000470
  - 20000473
  - 20000479
  - 20000480
  - 20000484
  - 20000486
  - 20000489
  - 20000494
  - 20000498
  - 20000499
  - 20000500
  - 20000502
  - 20000503
  - 20000507
  - 20000508
  - 20000511
  - 20000519
  - 20000527
  - 20000530
  - 20000531
  - 20000532
  - 20000534
  - 20000540
  - 20000544
  - 20000557
  - 20000568
  - 20000572
  - 20000573
  - 20000577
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
