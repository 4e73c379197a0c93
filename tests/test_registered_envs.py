"""Every environment registered under the ``impedance_envs/`` namespace (Gymnasium tests/envs/test_envs.py and
dm_control suite_test.py style): a new env is tested the moment it is added to ENV_SPECS."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import impedance_envs  # noqa: F401  (registers the ids)
from impedance_envs._registration import NAMESPACE

ENV_IDS = sorted(env_id for env_id in gym.registry if env_id.startswith(f"{NAMESPACE}/"))
N_FUZZ = 1000


def _make(env_id, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, disable_env_checker=True, **kwargs)


def _rollout(env, seed, n, action_seed=0):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(action_seed)
    out = [obs]
    rewards = []
    for _ in range(n):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs)
    return np.array(out), np.array(rewards)


def test_registry_is_not_empty():
    assert len(ENV_IDS) >= 3, ENV_IDS


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id):
    from gymnasium.utils.env_checker import check_env

    env = _make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(_make(env_id).unwrapped, warn=False, skip_render_check=True)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_identical_rollouts(env_id):
    a_obs, a_rew = _rollout(_make(env_id), 123, 60)
    b_obs, b_rew = _rollout(_make(env_id), 123, 60)
    np.testing.assert_array_equal(a_obs, b_obs)
    np.testing.assert_array_equal(a_rew, b_rew)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_resets_are_randomized(env_id):
    # a few steps after each reset, so that a sampled quantity the first observation does not show appears
    runs = [_rollout(_make(env_id), seed, 5)[0] for seed in range(4)]
    distinct = {r.tobytes() for r in runs}
    assert len(distinct) == len(runs)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickle_roundtrip_continues_identically(env_id):
    env = _make(env_id)
    env.reset(seed=5)
    env.action_space.seed(1)
    actions = [env.action_space.sample() for _ in range(10)]
    for a in actions[:5]:
        env.step(a)
    clone = pickle.loads(pickle.dumps(env))
    for a in actions[5:]:
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_fuzzed_actions_give_finite_observations_and_rewards(env_id):
    env = _make(env_id)
    space = env.action_space
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    lo, hi = space.low, space.high
    for i in range(N_FUZZ):
        kind = i % 5
        if kind == 0:
            a = lo.copy()
        elif kind == 1:
            a = hi.copy()
        elif kind == 2:
            a = np.where(rng.random(space.shape) < 0.5, lo, hi).astype(space.dtype)  # random corners (+-1)
        elif kind == 3:
            a = (-1.0) ** (i // 5) * np.ones(space.shape, dtype=space.dtype)
            a = np.clip(a, lo, hi)
        else:
            a = rng.uniform(lo, hi).astype(space.dtype)
        obs, r, term, trunc, info = env.step(a)
        assert np.all(np.isfinite(obs)), (i, obs)
        assert np.isfinite(r), (i, r)
        if term or trunc:
            obs, _ = env.reset()


def test_every_registered_env_has_its_reward_formula_checked():
    """Each id's reward terms are recomputed from its docstring's formulas, divergence included, in
    tests/test_reward_formulas.py (a sum of the env's own terms could not catch a wrong term)."""
    import test_reward_formulas as formulas

    assert set(formulas.CHECKED_ENVS) == set(ENV_IDS)
    for env_id, names in formulas.CHECKED_ENVS.items():
        assert names and all(callable(getattr(formulas, n, None)) for n in names), env_id


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_metrics_present_at_episode_end(env_id):
    env = _make(env_id)
    env.reset(seed=4)
    env.action_space.seed(4)
    limit = env.spec.max_episode_steps or 10_000
    for _ in range(limit + 1):
        _, _, term, trunc, info = env.step(env.action_space.sample())
        if term or trunc:
            break
    assert term or trunc
    assert "metrics" in info and isinstance(info["metrics"], dict) and info["metrics"]
