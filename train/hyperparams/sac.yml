# SAC hyperparameters per env id (rl-baselines3-zoo layout): an entry is merged over `default`.
# buffer_size is kept near the step budget: the replay buffer is written into every checkpoint.
default:
  n_timesteps: 100000
  n_envs: 1
  policy: MlpPolicy
  normalize: false
  learning_rate: 3.0e-4
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs:
    net_arch: [256, 256]

Pendulum-v1:
  n_timesteps: 20000
  learning_rate: 1.0e-3
