"""td3.yml in rl-baselines3-zoo's format: `python -m rl_zoo3.train --algo td3 --conf-file train/hyperparams/td3.py ...`
(see train/zoo.py)."""

from train.zoo import zoo_hyperparams

hyperparams = zoo_hyperparams("td3")
