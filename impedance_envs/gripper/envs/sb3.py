"""Stable-Baselines3 adapter: the batched gripper env as an SB3 ``VecEnv`` (one compiled call per step)."""

from __future__ import annotations

import numpy as np

from impedance_envs._sb3 import BatchedSB3VecEnv
from impedance_envs.gripper.envs.base import GripperVectorEnv


class GripperSB3VecEnv(BatchedSB3VecEnv):
    """SB3 ``VecEnv`` over a :class:`~impedance_envs.gripper.envs.base.GripperVectorEnv` (the conventions of
    :class:`~impedance_envs._sb3.BatchedSB3VecEnv`); the vector env's info holds arrays over all envs."""

    VECTOR_ENV = GripperVectorEnv

    def env_infos(self, info: dict, done: np.ndarray) -> list[dict]:
        infos = [{} for _ in range(self.num_envs)]
        for key, v in info.items():
            if key.startswith("reward_"):
                for row, value in zip(infos, v.tolist(), strict=True):  # one conversion per key, not per env
                    row[key] = value
        metrics = info.get("metrics", {})
        for i in np.flatnonzero(done):
            infos[i]["metrics"] = {k: v[i].item() for k, v in metrics.items()}
        return infos

    def baseline_action(self) -> np.ndarray:
        return self.venv.baseline_action()


def make_sb3_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None, **kwargs) -> GripperSB3VecEnv:
    """SB3 VecEnv of ``n_envs`` batched gripper envs of ``env_id`` (e.g. "impedance_envs/GripperGrasp-v0");
    ``kwargs`` go to the env constructor. Env i is seeded with seed + i."""
    return GripperSB3VecEnv.make(env_id, n_envs, seed, **kwargs)
