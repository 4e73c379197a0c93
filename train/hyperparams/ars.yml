# ARS hyperparameters per env id (rl-baselines3-zoo layout): an entry is merged over `default`.
# train.ars.ARS = sb3_contrib's ARS (Mania et al. 2018) with common_objects and exact resume (see its docstring).
# One update scores 2 n_delta candidates, each for n_eval_episodes episodes (default: n_envs, one batched
# pass); learning_rate is the step size before the division by n_top x the returns' standard deviation
# (the paper's alpha); delta_std is the parameter noise (the paper's nu). Meta keys as in ppo.yml.
default:
  n_timesteps: 1000000
  n_envs: 1
  policy: LinearPolicy
  normalize: false
  n_delta: 8
  learning_rate: 0.02
  delta_std: 0.05
  policy_kwargs:
    with_bias: true

Pendulum-v1:
  n_timesteps: 100000

# Gripper envs: a linear policy on the normalized observation (the paper's V2: obs statistics updated while
# candidates are scored, rewards left alone since ARS divides by the returns' std), with an output bias so it
# can start at the tuned constant (init_action: tuned) or, at zero weights, at the analog schedule (residual
# mode). 16 batched envs x 500-step episodes: one candidate = 8000 env steps, one update (8 directions) =
# 128k steps. Both candidates of a direction meet the same 16 objects (common_objects).
impedance_envs/GripperGrasp-v0: &gripper
  n_timesteps: 4000000
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: false}
  n_delta: 8
  learning_rate: 0.02
  delta_std: 0.03
  common_objects: true
  policy_kwargs:
    with_bias: true

impedance_envs/GripperTransport-v0: *gripper
impedance_envs/GripperPosition-v0: *gripper
