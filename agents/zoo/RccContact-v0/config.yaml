args:
  env: impedance_envs/RccContact-v0
  algo: ppo
  seed: 0
  total_timesteps: 300000
  n_envs: 8
  vectorization: auto
  hyperparams: null
  hp:
  - init_action=tuned
  - 'policy_kwargs={log_std_init: -2.0, net_arch: {pi: [64, 64], vf: [64, 64]}, activation_fn:
    tanh}'
  - 'wrappers=[{force_band_bonus: {band: 0.05, weight: 0.01}}, {reward_terms: {weights:
    {reward_success: 0.0}}}]'
  run_dir: runs/contact_final_s0
  resume: null
  checkpoint_freq: 50000
  keep_checkpoints: 20
  eval_freq: 50000
  eval_episodes: 20
  eval_seed: 1000000
  torch_threads: 1
  progress_bar: false
  verbose: 0
hyperparams:
  n_timesteps: 1000000
  n_envs: 8
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
  n_steps: 300
  batch_size: 600
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    log_std_init: -2.0
    net_arch:
      pi:
      - 64
      - 64
      vf:
      - 64
      - 64
    activation_fn: tanh
  init_action:
  - -0.5068010644404312
  - -0.6434573462339768
  - 0.9686685072694495
  wrappers:
  - force_band_bonus:
      band: 0.05
      weight: 0.01
  - reward_terms:
      weights:
        reward_success: 0.0
