"""Stable-Baselines3 adapter: the batched RCC env (:mod:`~impedance_envs.rcc.envs.vector`) as an SB3 ``VecEnv``."""

from __future__ import annotations

import numpy as np

from impedance_envs._sb3 import BatchedSB3VecEnv
from impedance_envs.rcc.envs.vector import _RccVectorEnv


class RccSB3VecEnv(BatchedSB3VecEnv):
    """SB3 ``VecEnv`` over a batched RCC env (the conventions of :class:`~impedance_envs._sb3.BatchedSB3VecEnv`).
    Its info follows Gymnasium's masked dicts (``info[k]``, ``info["_" + k]``); a finished env's step info,
    ``metrics`` included, is in ``final_info``."""

    VECTOR_ENV = _RccVectorEnv

    def env_infos(self, info: dict, done: np.ndarray) -> list[dict]:
        final = info.get("final_info", {})
        infos = [{} for _ in range(self.num_envs)]
        for src, rows in ((info, ~done), (final, done)):  # a finished env's step info is its final_info
            for key, v in src.items():
                if key.startswith("reward_"):
                    values = v.tolist()  # one conversion per key, not per env
                    for i in np.flatnonzero(src[f"_{key}"] & rows).tolist():
                        infos[i][key] = values[i]
        metrics = final.get("metrics", {})
        for i in np.flatnonzero(done):
            infos[i]["metrics"] = {k: v[i].item() for k, v in metrics.items() if not k.startswith("_")}
        return infos


def make_sb3_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None, **kwargs) -> RccSB3VecEnv:
    """SB3 VecEnv of ``n_envs`` batched RCC envs of ``env_id`` (e.g. "impedance_envs/RccContact-v0");
    ``kwargs`` go to the env constructor. Env i is seeded with seed + i."""
    return RccSB3VecEnv.make(env_id, n_envs, seed, **kwargs)
