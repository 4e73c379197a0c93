"""rl-baselines3-zoo trains the envs the way its users expect: ``python -m rl_zoo3.train --env <id>
--gym-packages impedance_envs --conf-file train/hyperparams/<algo>.py``, with our hyperparameters."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from train.hyperparams import load_hyperparams, parse_policy_kwargs
from train.zoo import to_zoo, zoo_hyperparams

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_zoo_conf_is_our_yaml(algo):
    import torch.nn as nn  # the name the zoo's exp_manager evaluates policy_kwargs with

    table = zoo_hyperparams(algo)
    assert "default" in table and "Pendulum-v1" in table
    for env_id, entry in table.items():
        ours = load_hyperparams(algo, env_id)
        for key, value in ours.items():
            if key == "policy_kwargs":
                assert eval(entry[key], {"nn": nn}) == parse_policy_kwargs(value)
            elif key not in ("wrappers", "action_noise"):
                assert entry[key] == value, (env_id, key)
        if "action_noise" in ours:
            assert entry["noise_type"] == ours["action_noise"]["type"]
            assert entry["noise_std"] == pytest.approx(ours["action_noise"]["sigma"])


def test_zoo_translates_wrappers_to_class_paths():
    entry = to_zoo({"wrappers": [{"history": {"length": 4}}]})
    assert entry == {"env_wrapper": [{"agents.wrappers.ObservationHistory": {"length": 4}}]}


def test_rl_zoo3_trains_a_gripper_env(tmp_path):
    pytest.importorskip("rl_zoo3", reason="rl_zoo3 is not installed (it is in the [test] extra)")
    # PYTHONPATH: the checkout, for train/hyperparams/ppo.py's `from train.zoo import ...` (the zoo execs it)
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "impedance_envs/GripperGrasp-v0",
           "--gym-packages", "impedance_envs", "--conf-file", str(REPO / "train" / "hyperparams" / "ppo.py"),
           "-n", "128", "--hyperparams", "n_envs:1", "n_steps:64", "batch_size:64", "n_epochs:1",
           "-f", "logs", "--seed", "0", "--eval-freq", "-1"]
    out = subprocess.run(cmd, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(REPO)}, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    run = tmp_path / "logs" / "ppo" / "impedance_envs-GripperGrasp-v0_1"
    model = run / "impedance_envs-GripperGrasp-v0.zip"
    assert model.is_file(), sorted(p.name for p in run.iterdir())
    saved = (run / "impedance_envs-GripperGrasp-v0" / "config.yml").read_text()
    assert "log_std_init=-1.0" in saved and "activation_fn=nn.Tanh" in saved  # our GripperGrasp-v0 entry
    assert (run / "impedance_envs-GripperGrasp-v0" / "vecnormalize.pkl").is_file()  # normalize: from our YAML

    from stable_baselines3 import PPO

    loaded = PPO.load(model, device="cpu")
    assert loaded.observation_space.shape == (20,) and loaded.action_space.shape == (5,)
