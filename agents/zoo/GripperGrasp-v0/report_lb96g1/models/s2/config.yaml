args:
  env: impedance_envs/GripperGrasp-v0
  algo: cmaes
  seed: 2
  total_timesteps: 3400000
  n_envs: 96
  vectorization: auto
  hyperparams: null
  hp:
  - popsize=6
  - sigma0=0.2
  - fixed_objects=[20000578, 20000583, 20000585, 20000590, 20000592, 20000597, 20000602,
    20000607, 20000611, 20000625, 20000628, 20000630, 20000638, 20000641, 20000643,
    20000648, 20000654, 20000664, 20000671, 20000674, 20000679, 20000684, 20000685,
    20000687, 20000688, 20000690, 20000691, 20000692, 20000699, 20000702, 20000703,
    20000704, 20000708, 20000714, 20000720, 20000721, 20000728, 20000730, 20000733,
    20000734, 20000735, 20000740, 20000746, 20000748, 20000752, 20000754, 20000755,
    20000757, 20000763, 20000764, 20000767, 20000768, 20000773, 20000775, 20000778,
    20000779, 20000780, 20000781, 20000782, 20000783, 20000786, 20000788, 20000791,
    20000799, 20000805, 20000807, 20000808, 20000811, 20000816, 20000817, 20000818,
    20000820, 20000822, 20000824, 20000826, 20000830, 20000833, 20000839, 20000840,
    20000846, 20000848, 20000849, 20000855, 20000856, 20000858, 20000859, 20000863,
    20000864, 20000867, 20000880, 20000881, 20000883, 20000884, 20000885, 20000886,
    20000887]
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
  run_dir: /work/runs/s12/LBG1/grasp_lb96g1_s2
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
  - 20000578
  - 20000583
  - 20000585
  - 20000590
  - 20000592
  - 20000597
  - 20000602
  - 20000607
  - 20000611
  - 20000625
  - 20000628
  - 20000630
  - 20000638
  - 20000641
  - 20000643
  - 20000648
  - 20000654
  - 20000664
  - 20000671
  - 20000674
  - 20000679
  - 20000684
  - 20000685
  - 20000687
  - 20000688
  - 20000690
  - 20000691
  - 20000692
  - 20000699
  - 20000702
  - 20000703
  - 20000704
  - 20000708
  - 20000714
  - 20000720
  - 20000721
  - 20000728
  - 20000730
  - 20000733
  - 20000734
  - 20000735
  - 20000740
  - 20000746
  - 20000748
  - 20000752
  - 20000754
  - 20000755
  - 20000757
  - 20000763
  - 20000764
  - 20000767
  - 20000768
  - 20000773
  - 20000775
  - 20000778
  - 20000779
  - 20000780
  - 20000781
  - 20000782
  - 20000783
  - 20000786
  - 20000788
  - 20000791
  - 20000799
  - 20000805
  - 20000807
  - 20000808
  - 20000811
  - 20000816
  - 20000817
  - 20000818
  - 20000820
  - 20000822
  - 20000824
  - 20000826
  - 20000830
  - 20000833
  - 20000839
  - 20000840
  - 20000846
  - 20000848
  - 20000849
  - 20000855
  - 20000856
  - 20000858
  - 20000859
  - 20000863
  - 20000864
  - 20000867
  - 20000880
  - 20000881
  - 20000883
  - 20000884
  - 20000885
  - 20000886
  - 20000887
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
