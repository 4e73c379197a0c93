"""The Stable-Baselines3 ``VecEnv`` over a batched Gymnasium ``VectorEnv`` of this package (one call per step for
every env), shared by the gripper's and the RCC's adapters; each device supplies how its vector env's info dict
becomes SB3's per-env info dicts (:meth:`BatchedSB3VecEnv.env_infos`)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv


class BatchedSB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over a vector env of type :attr:`VECTOR_ENV` built with ``autoreset_mode=SAME_STEP``.

    SB3 conventions: ``step`` auto-resets finished envs and returns their last observation in
    ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]``; per-env info dicts carry the
    ``reward_*`` terms and, at episode end, ``metrics`` and ``episode_done``. ``seed(s)`` seeds env i with s + i
    at the next reset, ``seed([s_0, ..., s_{n-1}])`` env i with s_i (a chosen object per env).
    """

    #: The vector env class this adapter wraps (set by each device's subclass).
    VECTOR_ENV: type = gym.vector.VectorEnv
    #: dtype of the returned rewards: float32 as SB3's DummyVecEnv stores them; ``train.envs.make_vec_env`` sets
    #: float64 under reward-shaping VecEnv wrappers, which then add their terms in float64 and round once at the
    #: end, as a wrapped single env's reward is rounded once by DummyVecEnv.
    reward_dtype: type = np.float32

    def __init__(self, venv):
        if not isinstance(venv, self.VECTOR_ENV):
            raise ValueError(f"venv must be a {self.VECTOR_ENV.__name__}, got {type(venv).__name__}")
        if venv.metadata["autoreset_mode"] != AutoresetMode.SAME_STEP:
            raise ValueError(f"{type(self).__name__} needs the vector env built with autoreset_mode='SameStep'")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.render_mode = getattr(venv, "render_mode", None)
        self._actions = None
        self._seed = None

    @classmethod
    def make(cls, env_id: str, n_envs: int = 1, seed: int | None = None, **kwargs) -> BatchedSB3VecEnv:
        """The adapter over ``gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point")``;
        ``kwargs`` go to the env constructor. Env i is seeded with seed + i."""
        import impedance_envs  # noqa: F401  (registers the ids)

        venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                            autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
        if not isinstance(venv, cls.VECTOR_ENV):
            raise ValueError(f"{env_id} is not a {cls.VECTOR_ENV.__name__}")
        env = cls(venv)
        if seed is not None:
            env.seed(seed)
        return env

    def env_infos(self, info: dict, done: np.ndarray) -> list[dict]:
        """Per-env info dicts (the ``reward_*`` terms, and ``metrics`` of the envs that are ``done``) from the
        vector env's info dict of one step."""
        raise NotImplementedError

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed, options=self._batched_options())
        self._seed = None
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def _batched_options(self) -> dict | None:
        """SB3's per-env ``set_options`` list as the vector env's one options dict: a key must be given to every
        env, with one value for all (``noise_seed`` may differ per env: it goes as a sequence, one per row)."""
        per_env = getattr(self, "_options", None) or []
        if not any(per_env):
            return None
        keys = set(per_env[0])
        out = {}
        for i, opts in enumerate(per_env):
            if set(opts) != keys:
                raise ValueError(f"set_options: env {i} has the keys {sorted(opts)}, env 0 {sorted(keys)}; the "
                                 "batched env takes the same keys for every env")
        for key in sorted(keys):
            values = [opts[key] for opts in per_env]
            if key == "noise_seed":
                out[key] = values
            elif all(v == values[0] for v in values):
                out[key] = values[0]
            else:
                raise ValueError(f"set_options: {key!r} differs between envs; the batched env takes one value for "
                                 "every env (only 'noise_seed' per env)")
        return out

    def seed(self, seed=None):
        if seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool)):
            self._seed = seed
            return [None if seed is None else seed + i for i in range(self.num_envs)]
        seeds = list(seed) if isinstance(seed, (list, tuple, np.ndarray)) else None
        if seeds is None or len(seeds) != self.num_envs or not all(
                isinstance(s, (int, np.integer)) and not isinstance(s, bool) and s >= 0 for s in seeds):
            raise ValueError(f"seed must be an integer or a list of {self.num_envs} integers >= 0 (one per env), "
                             f"got {seed!r}")
        self._seed = [int(s) for s in seeds]
        return list(self._seed)

    def step_async(self, actions):
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        done = term | trunc
        infos = self.env_infos(info, done)
        for i in np.flatnonzero(done):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            infos[i]["episode_done"] = True
        return obs, rew.astype(self.reward_dtype), done, infos

    def close(self):
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None):
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        return [getattr(self.venv, method_name)(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        return list(self.venv.render() or []) if self.render_mode is not None else []

    def _get_indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices
