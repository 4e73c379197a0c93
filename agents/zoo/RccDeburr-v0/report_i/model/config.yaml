args:
  env: impedance_envs/RccDeburr-v0
  algo: ppo
  seed: 0
  total_timesteps: 150000
  n_envs: 8
  vectorization: auto
  hyperparams: null
  hp:
  - 'env_kwargs={frame_skip: 10}'
  - init_action=tuned
  - n_steps=256
  - batch_size=512
  - 'policy_kwargs={log_std_init: -2.0, net_arch: {pi: [64, 64], vf: [64, 64]}, activation_fn:
    tanh}'
  run_dir: runs/deburrI_s0
  resume: null
  checkpoint_freq: 20000
  keep_checkpoints: 20
  eval_freq: 20000
  eval_episodes: 10
  eval_seed: 1000000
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
  n_steps: 256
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
  init_action:
  - -0.29103718237793963
  - -0.9908626592290443
  - 0.952950629079358
