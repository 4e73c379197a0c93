# CMA-ES hyperparameters per env id (rl-baselines3-zoo layout): an entry is merged over `default`.
# train.cmaes.CMAES = CMA-ES (Hansen 2016, the `cma` package) over the policy's parameters, ARS's policies and
# scoring (see its docstring): a generation scores `popsize` candidates (None: cma's default 4 + 3 ln n), each
# for n_eval_episodes episodes (default: n_envs, one batched pass), all on the same objects (common_objects);
# fixed_objects: the same objects in every generation too; elitist (with fixed_objects): the best candidate
# scored so far is the policy instead of the search mean; fresh_noise (with fixed_objects): new sensor-noise
# realizations of the fixed objects each generation (elitist then re-scores the kept candidate each time);
# sigma0 is the start step in parameter units. Meta keys as in ppo.yml.
default:
  n_timesteps: 1000000
  n_envs: 1
  policy: LinearPolicy
  normalize: false
  sigma0: 0.05
  policy_kwargs:
    with_bias: true

Pendulum-v1:
  n_timesteps: 200000

# Gripper envs: a linear gain schedule a = clip(W obs + b) on the raw observation (no normalization: a subset
# such as the target force is already of order one), started at the tuned constant (init_action: tuned, W = 0).
# 64 batched envs x 500-step episodes: one candidate = 32,000 env steps, one generation of 10 = 320k.
impedance_envs/GripperGrasp-v0: &gripper
  n_timesteps: 16000000
  n_envs: 64
  popsize: 10
  sigma0: 0.1
  init_action: tuned

impedance_envs/GripperTransport-v0: *gripper
impedance_envs/GripperPosition-v0: *gripper
