"""agents/: wrappers change what they say and nothing else; a saved agent loads as a policy; the sweep runs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import impedance_envs  # noqa: F401
from agents.policies import load_agent
from agents.wrappers import ForceBandBonus, ObservationHistory, apply_wrappers
from train.train import parse_args, train

GRASP = "impedance_envs/GripperGrasp-v0"


def test_observation_history_stacks_newest_last():
    env = ObservationHistory(gym.make("Pendulum-v1"), length=3)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (9,) and np.array_equal(obs[:3], obs[6:])
    nxt, *_ = env.step(np.zeros(1, np.float32))
    assert np.array_equal(nxt[:6], obs[3:]) and env.observation_space.contains(nxt)


def test_force_band_bonus_adds_its_term_and_leaves_metrics_alone():
    plain = gym.make(GRASP)
    shaped = apply_wrappers(gym.make(GRASP), [{"force_band_bonus": {"band": 0.5, "weight": 2.0}}])
    assert isinstance(shaped, ForceBandBonus)
    for env in (plain, shaped):
        env.reset(seed=3)
    action = np.zeros(plain.action_space.shape, np.float32)
    bonus_total = 0.0
    while True:
        _, r0, te0, tr0, i0 = plain.step(action)
        _, r1, te1, tr1, i1 = shaped.step(action)
        assert i1["reward_band"] in (0.0, 2.0)
        assert r1 == pytest.approx(r0 + i1["reward_band"])
        bonus_total += i1["reward_band"]
        if te0 or tr0:
            assert te1 == te0 and tr1 == tr0
            break
    assert bonus_total > 0  # the analog baseline does spend time within 50 % of the target
    assert i0["metrics"] == i1["metrics"]


def test_saved_agent_loads_with_its_env_and_frozen_statistics(tmp_path):
    argv = ["--env", "Pendulum-v1", "--algo", "ppo", "--run-dir", str(tmp_path), "--total-timesteps", "64",
            "--no-progress-bar", "--hp", "n_steps=64", "batch_size=64", "n_epochs=1", "n_envs=1",
            "policy_kwargs={net_arch: [8]}", "wrappers=[{history: {length: 2}}]"]
    train(*parse_args(argv))
    agent = load_agent(tmp_path / "final.zip")
    env = agent.make_env()
    assert env.observation_space.shape == (6,)
    mean_before = agent.vecnorm.obs_rms.mean.copy()
    obs, _ = env.reset(seed=0)
    a1, _ = agent.predict(obs)
    a2, _ = agent.predict(obs)
    assert np.array_equal(a1, a2) and np.array_equal(agent.vecnorm.obs_rms.mean, mean_before)


def test_sweep_runs_trials_into_a_database(tmp_path):
    optuna = pytest.importorskip("optuna")
    from train.sweep import main

    storage = f"sqlite:///{tmp_path / 'sweep.db'}"
    main(["--env", "Pendulum-v1", "--algo", "ppo", "--seeds", "0", "1", "--total-timesteps", "64", "--storage",
          storage, "--study", "t", "--sweep-dir", str(tmp_path / "trials"), "--eval-episodes", "1", "--train-args",
          "--n-envs", "1", "--hp", "n_steps=64", "batch_size=64", "n_epochs=1", "policy_kwargs={net_arch: [8]}"])
    study = optuna.load_study(study_name="t", storage=storage)
    assert sorted(t.params["seed"] for t in study.trials) == [0, 1]
    assert all((tmp_path / "trials" / f"trial_{t.number:04d}" / "final.zip").exists() for t in study.trials)
