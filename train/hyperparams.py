"""Per-env hyperparameters in YAML, rl-baselines3-zoo's layout.

``train/hyperparams/<algo>.yml`` maps an env id (or ``default``) to a flat dict. The entry for the id is
merged over ``default``. Keys that are not keyword arguments of the SB3 algorithm are consumed here:

* ``n_timesteps``   -- default training budget (``--total-timesteps`` overrides it);
* ``n_envs``        -- default number of parallel envs (``--n-envs`` overrides it);
* ``policy``        -- SB3 policy name (``MlpPolicy``);
* ``normalize``     -- ``true``/``false`` or a dict of :class:`VecNormalize` kwargs;
* ``env_kwargs``    -- kwargs for ``gym.make``;
* ``wrappers``      -- list of ``{name: kwargs}`` from :data:`agents.wrappers.WRAPPERS`;
* ``action_noise``  -- ``{type: normal|ornstein-uhlenbeck, sigma: float}`` (off-policy only);
* ``init_action``   -- ``tuned`` or a list: the first policy's deterministic action (residual learning from
  the tuned constant baseline, :mod:`train.init_action`).

``policy_kwargs`` is a dict parsed structurally -- ``activation_fn`` by name from :data:`ACTIVATIONS`,
``net_arch`` as a list or ``{pi: [...], vf: [...]}`` -- never by ``eval``. Learning rates and clip ranges may
be ``lin_<float>`` (linear decay to 0, as in the zoo).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"

ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU", "gelu": "GELU"}
#: Keys of a YAML entry that are not SB3 algorithm kwargs.
META_KEYS = ("n_timesteps", "n_envs", "policy", "normalize", "env_kwargs", "wrappers", "action_noise", "init_action",
             "init_parameters")
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf", "delta_std")


def load_hyperparams(algo: str, env_id: str, path: str | Path | None = None) -> dict[str, Any]:
    """The merged (``default`` <- ``env_id``) YAML entry for ``algo``, unparsed (what is saved with a run)."""
    path = Path(path) if path else HYPERPARAMS_DIR / f"{algo}.yml"
    with open(path) as f:
        table = yaml.safe_load(f) or {}
    if "default" not in table:
        raise ValueError(f"{path}: needs a 'default:' entry")
    merged = copy.deepcopy(table["default"])
    entry = table.get(env_id, {}) or {}
    for key, value in entry.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


def linear_schedule(initial: float):
    """Linear decay from ``initial`` to 0 over the run (SB3 passes progress_remaining 1 -> 0)."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    schedule.initial = initial  # type: ignore[attr-defined]
    return schedule


def parse_policy_kwargs(raw: dict[str, Any] | None) -> dict[str, Any]:
    """Structural parse of ``policy_kwargs``: names become torch classes, lists stay lists."""
    import torch.nn as nn

    out = dict(raw or {})
    if "activation_fn" in out:
        name = str(out["activation_fn"]).lower()
        if name not in ACTIVATIONS:
            raise ValueError(f"policy_kwargs.activation_fn: unknown {name!r}; choose from {sorted(ACTIVATIONS)}")
        out["activation_fn"] = getattr(nn, ACTIVATIONS[name])
    if "net_arch" in out:
        arch = out["net_arch"]
        if isinstance(arch, dict):
            out["net_arch"] = {k: [int(n) for n in v] for k, v in arch.items()}
        elif isinstance(arch, list):
            out["net_arch"] = [int(n) for n in arch]
        else:
            raise ValueError(f"policy_kwargs.net_arch must be a list or a dict of lists, got {arch!r}")
    return out


def _parse_schedule(key: str, value: Any):
    if isinstance(value, str):
        if value.startswith("lin_"):
            return linear_schedule(float(value[4:]))
        raise ValueError(f"{key}: expected a number or 'lin_<float>', got {value!r}")
    return float(value)


def split_hyperparams(hp: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(algo_kwargs, meta)``: kwargs ready for the SB3 constructor and the meta keys (see module doc)."""
    meta = {k: copy.deepcopy(hp[k]) for k in META_KEYS if k in hp}
    kwargs = {k: copy.deepcopy(v) for k, v in hp.items() if k not in META_KEYS}
    for key in SCHEDULE_KEYS:
        if key in kwargs:
            kwargs[key] = _parse_schedule(key, kwargs[key])
    if "policy_kwargs" in kwargs:
        kwargs["policy_kwargs"] = parse_policy_kwargs(kwargs["policy_kwargs"])
    if "train_freq" in kwargs and isinstance(kwargs["train_freq"], list):
        kwargs["train_freq"] = (int(kwargs["train_freq"][0]), str(kwargs["train_freq"][1]))
    meta.setdefault("policy", "MlpPolicy")
    return kwargs, meta


def make_action_noise(spec: dict[str, Any] | None, n_actions: int):
    """SB3 action noise from ``{type, sigma}``; ``None`` if no spec."""
    if not spec:
        return None
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    sigma = float(spec.get("sigma", 0.1)) * np.ones(n_actions)
    kind = spec.get("type", "normal")
    if kind == "normal":
        return NormalActionNoise(np.zeros(n_actions), sigma)
    if kind == "ornstein-uhlenbeck":
        return OrnsteinUhlenbeckActionNoise(np.zeros(n_actions), sigma)
    raise ValueError(f"action_noise.type: unknown {kind!r} (normal, ornstein-uhlenbeck)")
