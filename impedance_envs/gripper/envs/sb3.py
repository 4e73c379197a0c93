"""Stable-Baselines3 adapter: the batched gripper env as an SB3 ``VecEnv`` (one compiled call per step)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from impedance_envs.gripper.envs.base import GripperVectorEnv


class GripperSB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over a :class:`~impedance_envs.gripper.envs.base.GripperVectorEnv`.

    SB3 conventions: ``step`` auto-resets finished envs and returns their last observation in
    ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]``; per-env info dicts carry the
    ``reward_*`` terms and, at episode end, ``metrics``. ``seed(s)`` seeds env i with s + i at the next reset.
    """

    def __init__(self, venv: GripperVectorEnv):
        if not isinstance(venv, GripperVectorEnv):
            raise ValueError(f"venv must be a GripperVectorEnv, got {type(venv).__name__}")
        if venv.metadata["autoreset_mode"] != AutoresetMode.SAME_STEP:
            raise ValueError("GripperSB3VecEnv needs the vector env built with autoreset_mode='SameStep'")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.render_mode = venv.render_mode
        self._actions = None
        self._seed = None
        self._options = None

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed, options=self._options)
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
        infos = [{} for _ in range(self.num_envs)]
        for key, v in info.items():
            if key.startswith("reward_"):
                for i in range(self.num_envs):
                    infos[i][key] = float(v[i])
        done = term | trunc
        if done.any():
            finals = info["final_obs"]
            metrics = info.get("metrics", {})
            for i in np.flatnonzero(done):
                infos[i]["terminal_observation"] = finals[i]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                infos[i]["metrics"] = {k: v[i].item() for k, v in metrics.items()}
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
        return list(self.venv.render() or [])

    def baseline_action(self) -> np.ndarray:
        return self.venv.baseline_action()

    def _get_indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


def make_sb3_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None, **kwargs) -> GripperSB3VecEnv:
    """SB3 VecEnv of ``n_envs`` batched gripper envs of ``env_id`` (e.g. "impedance_envs/GripperGrasp-v0");
    ``kwargs`` go to the env constructor. Env i is seeded with seed + i."""
    import impedance_envs  # noqa: F401  (registers the ids)

    venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    if not isinstance(venv, GripperVectorEnv):
        raise ValueError(f"{env_id} is not a batched gripper env")
    env = GripperSB3VecEnv(venv)
    if seed is not None:
        env.seed(seed)
    return env
