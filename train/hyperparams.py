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
* ``init_action``   -- start the policy's mean action here (residual learning around a baseline): a list
  (one value per action dimension in [-1, 1], the action box normalized: -1 = low, +1 = high) or ``tuned`` /
  ``analog`` (the constant action of that baseline, :func:`resolve_init_action`); see :func:`set_initial_action`.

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
META_KEYS = ("n_timesteps", "n_envs", "policy", "normalize", "env_kwargs", "wrappers", "action_noise",
             "init_action")
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")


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


def resolve_init_action(spec: Any, env_id: str, n_actions: int) -> list[float]:
    """The ``init_action`` hyperparameter as numbers: a list of ``n_actions`` values in [-1, 1], or the constant
    action of the baseline ``tuned`` (the shipped :mod:`eval.tune` result) or ``analog`` (the paper's controller
    as a constant action: the zero residual of the gripper, the paper's fixed H of the RCC)."""
    import numpy as np

    if spec == "tuned":
        from impedance_envs.baselines.tuned import tuned_values

        values = tuned_values(env_id)["action"]
    elif spec == "analog":
        from eval.tune import analog_action

        values = analog_action(env_id)
    elif isinstance(spec, (list, tuple)):
        values = spec
    else:
        raise ValueError(f"init_action: expected a list of numbers, 'tuned' or 'analog', got {spec!r}")
    try:
        out = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ValueError(f"init_action: expected numbers, got {values!r}") from None
    if len(out) != n_actions or not all(np.isfinite(out)) or max(abs(v) for v in out) > 1.0:
        raise ValueError(f"init_action: expected {n_actions} finite values in [-1, 1], got {out}")
    return out


def set_initial_action(model, action: list[float]) -> None:
    """Put the deterministic action of a freshly built SB3 model at ``action`` ([-1, 1]: the normalized box).

    PPO: the bias of the Gaussian mean layer (``action_net``; SB3 initialises its weights with gain 0.01, so the
    mean starts within about 1e-2 of the bias for normalized observations). SAC/TD3: the actor's last linear
    layer scaled to the same 0.01 gain and its bias set to atanh(action) (their actions are tanh-squashed;
    clipped to +-0.999 first).
    """
    import numpy as np
    import torch
    from stable_baselines3 import PPO

    a = np.asarray(action, dtype=np.float32)
    with torch.no_grad():
        if isinstance(model, PPO):
            low, high = model.action_space.low, model.action_space.high
            # PPO's mean lives in the env's action units (clipped to the box when acting)
            model.policy.action_net.bias.copy_(torch.as_tensor(a * (high - low) / 2 + (high + low) / 2))
            return
        u = np.arctanh(np.clip(a, -0.999, 0.999)).astype(np.float32)
        actors = [model.actor] + ([model.actor_target] if getattr(model, "actor_target", None) is not None else [])
        for actor in actors:
            last = actor.mu if isinstance(actor.mu, torch.nn.Linear) else \
                [m for m in actor.mu.modules() if isinstance(m, torch.nn.Linear)][-1]
            last.weight.mul_(0.01)
            last.bias.copy_(torch.as_tensor(u))
