"""Stable-Baselines3 adapter: the batched RCC env (:mod:`~impedance_envs.rcc.envs.vector`) as an SB3 ``VecEnv``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from impedance_envs.rcc.envs.vector import _RccVectorEnv


class RccSB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over a batched RCC env built with ``autoreset_mode=SAME_STEP``.

    SB3 conventions: ``step`` auto-resets finished envs and returns their last observation in
    ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]``; per-env info dicts carry the
    ``reward_*`` terms and, at episode end, ``metrics`` (the final step's, from ``final_info``). ``seed(s)``
    seeds env i with s + i at the next reset.
    """

    def __init__(self, venv: _RccVectorEnv):
        if not isinstance(venv, _RccVectorEnv):
            raise ValueError(f"venv must be a batched RCC env, got {type(venv).__name__}")
        if venv.metadata["autoreset_mode"] != AutoresetMode.SAME_STEP:
            raise ValueError("RccSB3VecEnv needs the vector env built with autoreset_mode='SameStep'")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.render_mode = None
        self._actions = None
        self._seed = None

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def seed(self, seed=None):
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def step_async(self, actions):
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        done = term | trunc
        final = info.get("final_info", {})
        infos = [{} for _ in range(self.num_envs)]
        for i in range(self.num_envs):
            src = final if done[i] else info  # a finished env's step info is its final_info
            for key, v in src.items():
                if key.startswith("reward_") and src[f"_{key}"][i]:
                    infos[i][key] = float(v[i])
        for i in np.flatnonzero(done):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            metrics = final.get("metrics", {})
            infos[i]["metrics"] = {k: v[i].item() for k, v in metrics.items() if not k.startswith("_")}
            infos[i]["episode_done"] = True
        return obs, rew.astype(np.float32), done, infos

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
        return []

    def _get_indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


def make_sb3_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None, **kwargs) -> RccSB3VecEnv:
    """SB3 VecEnv of ``n_envs`` batched RCC envs of ``env_id`` (e.g. "impedance_envs/RccContact-v0");
    ``kwargs`` go to the env constructor. Env i is seeded with seed + i."""
    import impedance_envs  # noqa: F401  (registers the ids)

    venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    if not isinstance(venv, _RccVectorEnv):
        raise ValueError(f"{env_id} is not a batched RCC env")
    env = RccSB3VecEnv(venv)
    if seed is not None:
        env.seed(seed)
    return env
