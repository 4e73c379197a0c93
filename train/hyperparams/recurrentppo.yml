# sb3-contrib RecurrentPPO hyperparameters per env id (rl-baselines3-zoo layout): an entry is merged over `default`.
# The policy is an LSTM ahead of PPO's actor and critic (MlpLstmPolicy): memory for identifying an unknown object
# from what the episode has shown so far. n_steps is per env; sequences are cut at rollout ends.
default:
  n_timesteps: 100000
  n_envs: 8
  policy: MlpLstmPolicy
  normalize: true
  n_steps: 128
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    lstm_hidden_size: 64
    net_arch: {pi: [64], vf: [64]}
    activation_fn: tanh

# Residual mode (the default): the zero action is the analog baseline. With `init_action: tuned` (or the
# `action_offset` wrapper) the first policy's deterministic action is the tuned constant; the episode's composite
# as the reward (`composite_penalty`), the env's per-step terms off, as the zoo's PPO recipes.
impedance_envs/GripperGrasp-v0:
  n_timesteps: 2000000
  n_envs: 64
  n_steps: 128
  batch_size: 2048
  n_epochs: 5
  gamma: 0.999
  gae_lambda: 0.99
  learning_rate: lin_1.0e-4
  clip_range: 0.1
  target_kl: 0.02
  normalize: {norm_obs: true, norm_reward: false}
  init_action: tuned
  env_kwargs: {reward_weights: {force: 0.0, impact: 0.0, centering: 0.0, chatter: 0.0}}
  wrappers: [{composite_penalty: {weight: 1.0}}]
  policy_kwargs:
    log_std_init: -3.0
    lstm_hidden_size: 64
    net_arch: {pi: [64], vf: [64]}
    activation_fn: tanh
