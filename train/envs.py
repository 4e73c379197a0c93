"""Building the envs a run trains and evaluates on: one place, used by train.train and eval.compare."""

from __future__ import annotations

from typing import Any
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

import impedance_envs  # noqa: F401  (registers the impedance_envs/ ids)
from agents.wrappers import VEC_WRAPPERS, apply_vec_wrappers, apply_wrappers
from impedance_envs.registry import record


def has_vector_entry_point(env_id: str) -> bool:
    spec = gym.spec(env_id)
    return getattr(spec, "vector_entry_point", None) is not None


def make_single_env(env_id: str, env_kwargs: dict | None = None, wrappers: list | None = None,
                    **make_kwargs) -> gym.Env:
    """``gym.make(env_id, **env_kwargs)`` wrapped by the run's observation wrappers."""
    env = gym.make(env_id, **(env_kwargs or {}), **make_kwargs)
    return apply_wrappers(env, wrappers)


def _batched_sb3_vec_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict):
    r = record(env_id)
    if r is None or r.batched_adapter is None:
        raise ValueError(f"{env_id}: no SB3 adapter for its batched VectorEnv is known (the record's "
                         "batched_adapter in impedance_envs.registry); use --vectorization dummy")
    module, _, name = r.batched_adapter.partition(":")
    return getattr(__import__(module, fromlist=[name]), name)(env_id, n_envs, seed, **env_kwargs)


def has_batched_adapter(env_id: str) -> bool:
    """Whether ``env_id`` has a batched VectorEnv and an SB3 adapter over it (its record's ``batched_adapter``)."""
    r = record(env_id)
    return r is not None and r.batched_adapter is not None and has_vector_entry_point(env_id)


def make_vec_env(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: dict | None = None,
    wrappers: list | None = None,
    vectorization: str = "auto",
):
    """An unnormalized SB3 VecEnv of ``n_envs`` copies, env ``i`` seeded ``seed + i`` at its first reset.

    ``vectorization``: ``"batched"`` -- the env's own batched VectorEnv (one compiled call for all copies),
    ``"dummy"`` -- SB3's DummyVecEnv of single envs, ``"subproc"`` -- one process per env, ``"auto"`` --
    batched when the env has one and every wrapper asked for has a VecEnv form
    (:data:`agents.wrappers.VEC_WRAPPERS`, applied over the batched env with the same observations and
    rewards), else dummy.
    """
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    names = [w if isinstance(w, str) else next(iter(w)) for w in wrappers or []]
    vec_ok = all(n in VEC_WRAPPERS for n in names)
    if vectorization == "auto":
        vectorization = "batched" if has_batched_adapter(env_id) and vec_ok else "dummy"
    if vectorization == "batched":
        if not vec_ok:
            raise ValueError(f"wrappers {names}: not all have a VecEnv form for the batched env "
                             f"({sorted(VEC_WRAPPERS)}); use --vectorization dummy")
        base = _batched_sb3_vec_env(env_id, n_envs, seed, dict(env_kwargs or {}))
        if not wrappers:
            return VecMonitor(base)
        base.reward_dtype = np.float64  # the wrappers' terms added in float64, rounded once (as DummyVecEnv does)
        return VecMonitor(_VecRewardsFloat32(apply_vec_wrappers(base, wrappers)))
    if vectorization not in ("dummy", "subproc"):
        raise ValueError(f"vectorization must be auto, batched, dummy or subproc, got {vectorization!r}")
    env_fn: Callable[[], gym.Env] = _EnvFactory(env_id, env_kwargs, wrappers)
    return sb3_make_vec_env(
        env_fn, n_envs=n_envs, seed=seed, vec_env_cls=SubprocVecEnv if vectorization == "subproc" else DummyVecEnv
    )


class _VecRewardsFloat32(VecEnvWrapper):
    """The rewards of a batched chain rounded to float32 once, after its reward-shaping VecEnv wrappers."""

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        return obs, np.asarray(rewards, dtype=np.float32), dones, infos


class _EnvFactory:
    """Picklable ``make_single_env`` closure (SubprocVecEnv and checkpointing pickle it)."""

    def __init__(self, env_id: str, env_kwargs: dict | None, wrappers: list | None):
        self.env_id, self.env_kwargs, self.wrappers = env_id, dict(env_kwargs or {}), list(wrappers or [])

    def __call__(self, **kwargs: Any) -> gym.Env:
        return make_single_env(self.env_id, self.env_kwargs, self.wrappers, **kwargs)
