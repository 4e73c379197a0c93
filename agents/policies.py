"""A saved agent as a policy: the SB3 model, its frozen normalization, and the env it was trained on.

    from agents.policies import load_agent
    agent = load_agent("agents/zoo/GripperGrasp-v0/model.zip")
    env = agent.make_env()                      # gym.make(id, **env_kwargs) + the run's wrappers
    obs, _ = env.reset(seed=0)
    action, _ = agent.predict(obs, deterministic=True)

``agent.predict`` has SB3's signature, so ``evaluate_policy`` and ``eval.compare`` score agents and the
baselines of :mod:`impedance_envs.baselines` with the same code. What a run trained with is read from the
``config.yaml`` written beside it by ``train.train`` (its algorithm, env kwargs and observation wrappers);
the VecNormalize statistics from ``<stem>_vecnormalize.pkl`` (or ``vecnormalize.pkl``) beside the zip.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml

from agents.wrappers import apply_wrappers


def find_vecnormalize(zip_path: str | Path) -> Path | None:
    zip_path = Path(zip_path)
    for cand in (zip_path.with_name(zip_path.stem + "_vecnormalize.pkl"), zip_path.with_name("vecnormalize.pkl")):
        if cand.exists():
            return cand
    return None


def find_run_config(zip_path: str | Path) -> dict[str, Any] | None:
    zip_path = Path(zip_path)
    for cand in (zip_path.with_name("config.yaml"), zip_path.parent.parent / "config.yaml"):
        if cand.exists():
            return yaml.safe_load(cand.read_text())
    return None


class Agent:
    """An SB3 model behind frozen VecNormalize statistics, with SB3's ``predict`` signature."""

    def __init__(self, model, vecnorm=None, env_id: str | None = None, env_kwargs: dict | None = None,
                 wrappers: list | None = None):
        self.model, self.vecnorm = model, vecnorm
        self.env_id, self.env_kwargs, self.wrappers = env_id, dict(env_kwargs or {}), list(wrappers or [])
        if vecnorm is not None:
            vecnorm.training = False  # frozen: evaluation never updates the statistics
            vecnorm.norm_reward = False

    def make_env(self, env_id: str | None = None, **make_kwargs) -> gym.Env:
        import impedance_envs  # noqa: F401

        env_id = env_id or self.env_id
        if env_id is None:
            raise ValueError("the agent has no run config: pass the env id")
        return apply_wrappers(gym.make(env_id, **self.env_kwargs, **make_kwargs), self.wrappers)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = self.vecnorm.normalize_obs(observation) if self.vecnorm is not None else observation
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


def load_agent(zip_path: str | Path) -> Agent:
    """The agent saved at ``zip_path`` (algorithm from the run config, else tried PPO, SAC, TD3, ARS, CMA-ES in
    turn)."""
    from train.train import ALGOS, algo_class

    zip_path = Path(zip_path)
    if not zip_path.exists():
        raise FileNotFoundError(zip_path)
    config = find_run_config(zip_path)
    classes = {name: algo_class(name) for name in ALGOS}
    if config is not None:
        model = classes[config["args"]["algo"]].load(zip_path, device="cpu")
        env_id, hp = config["args"]["env"], config["hyperparams"]
    else:
        model, env_id, hp = None, None, {}
        for cls in classes.values():
            try:
                model = cls.load(zip_path, device="cpu")
                break
            except Exception:  # noqa: BLE001  (a zip of another algorithm)
                continue
        if model is None:
            raise ValueError(f"{zip_path}: not loadable as PPO, SAC, TD3, ARS or CMA-ES")
    stats = find_vecnormalize(zip_path)
    vecnorm = pickle.loads(stats.read_bytes()) if stats else None
    return Agent(model, vecnorm, env_id, hp.get("env_kwargs"), hp.get("wrappers"))
