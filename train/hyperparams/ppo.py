"""ppo.yml in rl-baselines3-zoo's format: `python -m rl_zoo3.train --algo ppo --conf-file train/hyperparams/ppo.py ...`
(see train/zoo.py)."""

from train.zoo import zoo_hyperparams

hyperparams = zoo_hyperparams("ppo")
