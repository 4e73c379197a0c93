"""sac.yml in rl-baselines3-zoo's format: `python -m rl_zoo3.train --algo sac --conf-file train/hyperparams/sac.py ...`
(see train/zoo.py)."""

from train.zoo import zoo_hyperparams

hyperparams = zoo_hyperparams("sac")
