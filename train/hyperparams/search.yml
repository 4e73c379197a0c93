# Search spaces of train.sweep, per algorithm: {low, high, log} for numbers, {choices: [...]} for categories.
ppo:
  learning_rate: {low: 1.0e-5, high: 3.0e-3, log: true}
  gamma: {choices: [0.95, 0.98, 0.99, 0.995]}
  ent_coef: {low: 1.0e-8, high: 1.0e-2, log: true}
  clip_range: {choices: [0.1, 0.2, 0.3]}
  n_epochs: {choices: [5, 10, 20]}
  policy_kwargs: {choices: [{net_arch: {pi: [64, 64], vf: [64, 64]}}, {net_arch: {pi: [128, 128], vf: [128, 128]}}]}
sac:
  learning_rate: {low: 1.0e-5, high: 3.0e-3, log: true}
  gamma: {choices: [0.95, 0.98, 0.99, 0.995]}
  tau: {choices: [0.005, 0.01, 0.02]}
  batch_size: {choices: [64, 128, 256]}
td3:
  learning_rate: {low: 1.0e-5, high: 3.0e-3, log: true}
  gamma: {choices: [0.95, 0.98, 0.99, 0.995]}
  batch_size: {choices: [64, 128, 256]}
ars:
  learning_rate: {low: 1.0e-3, high: 1.0e-1, log: true}
  delta_std: {low: 5.0e-3, high: 1.0e-1, log: true}
  n_delta: {choices: [4, 8, 16]}
cmaes:
  # sigma0 in parameter units (train.cmaes): below the tuned gripper actions' sharpness (~0.02) up to a broad search
  sigma0: {low: 5.0e-3, high: 2.0e-1, log: true}
  popsize: {choices: [6, 10, 16]}
