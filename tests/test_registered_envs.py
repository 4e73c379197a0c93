"""Every environment registered under the ``impedance_envs/`` namespace (Gymnasium tests/envs/test_envs.py and
dm_control suite_test.py style): a new env is tested the moment its record is added to
``impedance_envs.registry.ENVS``."""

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
    # steps after each reset, so that a sampled quantity the first observation does not show appears (the
    # deburring wheel starts one radius before the part: the part's properties show on contact, ~0.2 s in)
    runs = [_rollout(_make(env_id), seed, 150)[0] for seed in range(4)]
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


# --- action policy (impedance_envs._validation.check_action, documented in every env docstring) -------------


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_raises_naming_the_index(env_id, bad):
    env = _make(env_id)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    for j in range(n):
        a = np.zeros(n, dtype=np.float32)
        a[j] = bad
        with pytest.raises(ValueError, match=rf"action\[{j}\] .*is {bad}: actions must be finite"):
            env.step(a)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_malformed_actions_raise_naming_the_action(env_id):
    env = _make(env_id)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    cases = [(0.5, rf"shape \({n},\), got shape \(\)"), (np.zeros((1, n)), rf"got shape \(1, {n}\)"),
             (np.zeros(n - 1), rf"got shape \({n - 1},\)"), (np.zeros(n + 1), rf"got shape \({n + 1},\)"),
             (np.zeros(n, complex), "dtype complex128"), ([None] + [0.0] * (n - 1), "dtype object"),
             ([True] * n, "dtype bool"), ("abc", "dtype <U3"), ([[0.0], [0.0, 1.0]], "real numeric array")]
    for action, message in cases:
        with pytest.raises(ValueError, match=r"^action .*" + message):
            env.step(action)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_out_of_box_actions_are_clipped(env_id):
    env = _make(env_id)
    env.reset(seed=3)
    env.action_space.seed(3)
    for _ in range(3):
        env.step(env.action_space.sample())
    n = env.action_space.shape[0]
    big = np.array([1e30, -1e30, 7.0, -2.0, 1.5, -1e3, 3.0][:n], dtype=np.float64)
    clone = pickle.loads(pickle.dumps(env))
    o1, r1, *_ = env.step(big)
    o2, r2, *_ = clone.step(np.clip(big, -1, 1).astype(np.float32))
    np.testing.assert_array_equal(o1, o2)
    assert r1 == r2


def test_rcc_non_finite_action_is_not_the_box_centre():
    # [inf, -1, -1] used to act as H_n = 0.5 h_max (the box centre) while [1e30, -1, -1] acted as h_max
    env = _make("impedance_envs/RccContact-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action\[0\] \('H_n'\) is inf"):
        env.step(np.array([np.inf, -1, -1]))
    env.step(np.array([1e30, -1, -1]))
    assert env.unwrapped.h_n == pytest.approx(env.unwrapped.h_max[0], rel=1e-12)


def test_gripper_nan_action_is_not_zero():
    # a NaN (or None) element of a gripper action used to act as 0, i.e. the analog baseline in residual mode
    env = _make("impedance_envs/GripperGrasp-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action\[2\] \('c'\) is nan"):
        env.step(np.array([0, 0, np.nan, 0, 0], dtype=np.float32))
    with pytest.raises(ValueError, match="dtype object"):
        env.step([0, 0, None, 0, 0])


VECTOR_IDS = [i for i in ENV_IDS if getattr(gym.spec(i), "vector_entry_point", None)]


@pytest.mark.parametrize("env_id", VECTOR_IDS)
def test_batched_env_names_the_row_and_the_index(env_id):
    short = {"duration": 0.01} if env_id.startswith(f"{NAMESPACE}/Gripper") else {}  # the RCC envs: full length
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", **short)
    venv.reset(seed=0)
    n = venv.single_action_space.shape[0]
    a = np.zeros((3, n), dtype=np.float32)
    a[2, 1] = np.nan
    label = "H_t" if "/Rcc" in env_id else "b"  # the action's second entry
    with pytest.raises(ValueError, match=rf"actions\[2, 1\] \(env 2, index 1, '{label}'\) is nan"):
        venv.step(a)
    with pytest.raises(ValueError, match=rf"actions must have shape \(3, {n}\), got shape \({n},\)"):
        venv.step(np.zeros(n, dtype=np.float32))  # no broadcasting of one action to every env
    with pytest.raises(ValueError, match="options must be a dict"):
        venv.reset(options="x")
    obs, *_ = venv.step(np.full((3, n), 5.0))  # clipped
    assert np.all(np.isfinite(obs))


def test_the_registry_is_what_gymnasium_registers():
    """Every record of ``impedance_envs.registry.ENVS`` is registered with its own entry points and episode length,
    and nothing else is registered under the namespace; every record names its baselines, criteria and composite
    over metrics and the criteria's metrics are ones eval.compare reports."""
    from impedance_envs.registry import ENVS

    assert sorted(r.id for r in ENVS) == ENV_IDS
    for r in ENVS:
        spec = gym.spec(r.id)
        assert spec.entry_point == r.entry_point and spec.max_episode_steps == r.max_episode_steps
        assert getattr(spec, "vector_entry_point", None) == r.vector_entry_point
        assert "analog" in r.baselines and r.criteria["primary"] and r.composite[1], r.id
        assert (r.batched_adapter is not None) == (r.vector_entry_point is not None), r.id


def test_importing_the_registry_is_cheap():
    """The registry and the registration import no env module (so no numba kernel of the gripper and no MuJoCo
    model of the RCC) and not MuJoCo itself: entry points are strings. (The package's ``__init__`` imports numba
    only to point its cache directory.)"""
    import subprocess
    import sys

    code = ("import sys, impedance_envs.registry, impedance_envs._registration; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'mujoco' "
            "or m.startswith(('impedance_envs.gripper', 'impedance_envs.rcc'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out
