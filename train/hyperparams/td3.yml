# TD3 hyperparameters per env id (rl-baselines3-zoo layout): an entry is merged over `default`.
default:
  n_timesteps: 100000
  n_envs: 1
  policy: MlpPolicy
  normalize: false
  learning_rate: 1.0e-3
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  action_noise: {type: normal, sigma: 0.1}
  policy_kwargs:
    net_arch: [400, 300]

Pendulum-v1:
  n_timesteps: 20000
