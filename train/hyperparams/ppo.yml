# PPO hyperparameters per env id (rl-baselines3-zoo layout): an entry is merged over `default`.
# Meta keys (n_timesteps, n_envs, policy, normalize, env_kwargs, wrappers) are documented in train/hyperparams.py.
default:
  n_timesteps: 100000
  n_envs: 4
  policy: MlpPolicy
  normalize: true
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh

Pendulum-v1:
  n_timesteps: 100000
  n_steps: 1024
  gae_lambda: 0.95
  gamma: 0.9
  n_epochs: 10
  learning_rate: 1.0e-3
  clip_range: 0.2

# Residual mode (the default): the zero action is the analog baseline, so the policy starts at it
# (SB3's 0.01-gain init of the action layer) with a small exploration std (log_std_init -1 -> 0.37,
# gains x 8**(+-0.37)).
impedance_envs/GripperGrasp-v0:
  n_timesteps: 2000000
  n_envs: 8
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  normalize: {norm_obs: true, norm_reward: true}
  policy_kwargs:
    log_std_init: -1.0
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh

impedance_envs/GripperPosition-v0:
  n_timesteps: 1000000
  n_envs: 8
  n_steps: 400
  batch_size: 400
  n_epochs: 10
  gamma: 0.98
  learning_rate: 3.0e-4
  normalize: {norm_obs: true, norm_reward: true}
  policy_kwargs:
    log_std_init: -1.0
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh

impedance_envs/GripperTransport-v0:
  n_timesteps: 1000000
  n_envs: 8
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  learning_rate: 3.0e-4
  normalize: {norm_obs: true, norm_reward: true}
  policy_kwargs:
    log_std_init: -1.0
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh

# RCC envs: absolute actions (the compensator H itself), so the agent starts from scratch.
impedance_envs/RccContact-v0:
  n_timesteps: 1000000
  n_envs: 8
  n_steps: 300
  batch_size: 600
  n_epochs: 10
  gamma: 0.99
  learning_rate: 3.0e-4
  normalize: {norm_obs: true, norm_reward: true}
  policy_kwargs:
    log_std_init: -1.0
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh

impedance_envs/RccDeburr-v0:
  n_timesteps: 600000
  n_envs: 8
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  learning_rate: 3.0e-4
  normalize: {norm_obs: true, norm_reward: true}
  policy_kwargs:
    log_std_init: -1.0
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh
