args:
  env: impedance_envs/GripperPosition-v0
  algo: ppo
  seed: 0
  total_timesteps: 1000000
  n_envs: 8
  vectorization: dummy
  hyperparams: null
  hp:
  - 'env_kwargs={reward_weights: {chatter: 0.5}}'
  run_dir: runs/position_ppo_chat05_s0
  resume: null
  checkpoint_freq: 100000
  keep_checkpoints: 2
  eval_freq: 100000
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
  n_steps: 400
  batch_size: 400
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
      pi:
      - 64
      - 64
      vf:
      - 64
      - 64
    activation_fn: tanh
    log_std_init: -1.0
  env_kwargs:
    reward_weights:
      chatter: 0.5
