args:
  env: impedance_envs/RccDeburr-v0
  algo: ppo
  seed: 2
  total_timesteps: 1500000
  n_envs: 64
  vectorization: auto
  hyperparams: null
  hp:
  - 'env_kwargs={frame_skip: 10}'
  - init_action=tuned
  - n_steps=64
  - batch_size=512
  - 'wrappers=[{history: {length: 4}}]'
  - 'policy_kwargs={log_std_init: -2.0, net_arch: {pi: [64, 64], vf: [64, 64]}, activation_fn:
    tanh}'
  run_dir: /work/runs/s6/deburrJ_s2
  resume: null
  checkpoint_freq: 300000
  keep_checkpoints: 2
  eval_freq: 300000
  eval_episodes: 10
  eval_seed: 1000000
  curve_freq: 0
  curve_objects: 20
  curve_seed: 2000000
  torch_threads: 1
  progress_bar: false
  verbose: 0
hyperparams:
  n_timesteps: 600000
  n_envs: 8
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
  n_steps: 64
  batch_size: 512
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
  env_kwargs:
    frame_skip: 10
  init_action: tuned
  wrappers:
  - history:
      length: 4
