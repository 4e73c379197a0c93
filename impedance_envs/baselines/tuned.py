"""The tuned fixed-gain baseline: the best constant action found on the training distribution.

The values ship with the package in ``impedance_envs/baselines/tuned/<EnvName>.json``, written by
``python -m eval.tune --env <id> ...`` (CMA-ES with a fixed seed on training reset seeds only, minimizing the
env's composite score ``eval.compare.COMPOSITE``); each file records its command, seed, budget, objects, wall
time and scores. The action is in the env's default action space (the gripper's residual mode: gains relative
to the analog schedule; the RCC: the compensator H and its corner).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

TUNED_DIR = Path(__file__).resolve().parent / "tuned"


def tuned_values(env_id: str) -> dict:
    """The shipped tuning result of ``env_id`` (``impedance_envs/<Name>`` or ``<Name>``)."""
    path = TUNED_DIR / (env_id.split("/")[-1] + ".json")
    if not path.exists():
        known = sorted(q.stem for q in TUNED_DIR.glob("*.json"))
        raise ValueError(f"no tuned values for {env_id!r} ({path} missing; run python -m eval.tune --env "
                         f"{env_id}); shipped: {known}")
    return json.loads(path.read_text())


class TunedFixedBaseline:
    """The same tuned action every step (SB3 ``predict`` interface), for any env with shipped values.

    Built on the env it acts in (default kwargs: the action space the values were tuned in); the action's size
    must match the env's action space (ValueError otherwise)."""

    def __init__(self, env, env_id: str | None = None):
        spec = getattr(env, "spec", None) or getattr(getattr(env, "unwrapped", env), "spec", None)
        env_id = env_id or (spec.id if spec is not None else None)
        if env_id is None:
            raise ValueError("TunedFixedBaseline needs the env id: pass env_id= for an env made without gym.make")
        self.values = tuned_values(env_id)
        self.action = np.asarray(self.values["action"], dtype=np.float32)
        shape = getattr(env, "single_action_space", env.action_space).shape
        if self.action.shape != tuple(shape):
            raise ValueError(f"tuned action for {env_id} has shape {self.action.shape}, the env's action space "
                             f"{tuple(shape)}: build the env with the kwargs of the tuning "
                             f"({self.values.get('env_kwargs', {})})")

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        if obs.ndim >= 2:
            return np.broadcast_to(self.action, (obs.shape[0],) + self.action.shape).copy(), state
        return self.action.copy(), state
