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

# Residual SAC from the tuned constant (`init_action: tuned`), the episode's composite as the reward
# (`composite_penalty`, the env's per-step terms off) as the zoo's PPO recipes; gamma 0.999 so that the end-of-
# episode score reaches the start of a 500-step episode (0.999^500 = 0.61); a small fixed entropy weight and
# initial std: the tuned point is sharp (agents/zoo/GripperGrasp-v0/noise_probe.py).
impedance_envs/GripperGrasp-v0:
  n_timesteps: 3000000
  n_envs: 64
  normalize: {norm_obs: true, norm_reward: false}
  buffer_size: 500000
  learning_starts: 20000
  batch_size: 256
  gamma: 0.999
  tau: 0.005
  train_freq: 1
  gradient_steps: 8
  ent_coef: 0.0001
  init_action: tuned
  env_kwargs: {reward_weights: {force: 0.0, impact: 0.0, centering: 0.0, chatter: 0.0}}
  wrappers: [{composite_penalty: {weight: 1.0}}]
  policy_kwargs:
    log_std_init: -3.0
    net_arch: [64, 64]
