args:
  env: impedance_envs/GripperGrasp-v0
  algo: ppo
  seed: 0
  total_timesteps: 1500000
  n_envs: 64
  vectorization: auto
  hyperparams: null
  hp:
  - n_steps=512
  - batch_size=4096
  - n_epochs=5
  - learning_rate=lin_1e-4
  - clip_range=0.1
  - target_kl=0.02
  - gamma=0.999
  - gae_lambda=0.99
  - init_action=tuned
  - 'policy_kwargs={log_std_init: -2.0, net_arch: {pi: [64, 64], vf: [64, 64]}, activation_fn:
    tanh}'
  - 'env_kwargs={reward_weights: {force: 0.0, impact: 0.0, centering: 0.0, chatter:
    0.0}}'
  - 'wrappers=[{composite_penalty: {weight: 1.0}}]'
  run_dir: runs/final/graspE_s0
  resume: null
  checkpoint_freq: 500000
  keep_checkpoints: 2
  eval_freq: 0
  eval_episodes: 5
  eval_seed: 1000000
  curve_freq: 250000
  curve_objects: 20
  curve_seed: 2000000
  torch_threads: 1
  progress_bar: false
  verbose: 0
hyperparams:
  n_timesteps: 2000000
  n_envs: 8
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
  n_steps: 512
  batch_size: 4096
  n_epochs: 5
  gamma: 0.999
  gae_lambda: 0.99
  learning_rate: lin_1e-4
  clip_range: 0.1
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
  target_kl: 0.02
  init_action: tuned
  env_kwargs:
    reward_weights:
      force: 0.0
      impact: 0.0
      centering: 0.0
      chatter: 0.0
  wrappers:
  - composite_penalty:
      weight: 1.0
