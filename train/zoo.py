"""This project's hyperparameter files in rl-baselines3-zoo's format, so that the zoo's own script trains the
envs with the same settings as ``train.train``:

    python -m rl_zoo3.train --algo ppo --env impedance_envs/GripperGrasp-v0 --gym-packages impedance_envs \\
        --conf-file train/hyperparams/ppo.py

``train/hyperparams/<algo>.py`` (the zoo execs a ``.py`` conf file and reads its ``hyperparams``) calls
:func:`zoo_hyperparams`, which reads ``<algo>.yml`` through :mod:`train.hyperparams` (one source): every entry
merged over ``default`` and translated where the formats differ -- ``policy_kwargs`` as the zoo's Python
expression string (``activation_fn=nn.Tanh``), ``wrappers`` as the zoo's ``env_wrapper`` (class paths),
``action_noise`` as ``noise_type``/``noise_std``. Schedules (``lin_<float>``), ``normalize`` (bool or dict),
``env_kwargs``, ``n_envs``, ``n_timesteps`` and ``policy`` mean the same in both.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from agents.wrappers import WRAPPERS
from train.hyperparams import (
    ACTIVATIONS,
    HYPERPARAMS_DIR,
    load_hyperparams,
    parse_policy_kwargs,
)


class _Code(str):
    """Source text written as it is (not quoted) by :func:`_expression`."""


def _expression(value: Any) -> str:
    """``value`` as the Python expression the zoo ``eval``s (dicts as ``dict(...)``)."""
    if isinstance(value, dict):
        return "dict(" + ", ".join(f"{k}={_expression(v)}" for k, v in value.items()) + ")"
    if isinstance(value, list):
        return "[" + ", ".join(_expression(v) for v in value) + "]"
    if isinstance(value, _Code):
        return str(value)
    return repr(value)


def to_zoo(entry: dict[str, Any]) -> dict[str, Any]:
    """One merged entry of ``train/hyperparams/<algo>.yml`` in the zoo's format (module docstring)."""
    out = dict(entry)
    if "policy_kwargs" in out:
        raw = dict(out["policy_kwargs"])
        parse_policy_kwargs(raw)  # validates the activation name and net_arch
        if "activation_fn" in raw:  # the zoo's exp_manager evaluates it with torch.nn imported as nn
            raw["activation_fn"] = _Code(f"nn.{ACTIVATIONS[str(raw['activation_fn']).lower()]}")
        out["policy_kwargs"] = _expression(raw)
    wrappers = out.pop("wrappers", None)
    if wrappers:
        specs = []
        for spec in wrappers:
            name, kwargs = (spec, {}) if isinstance(spec, str) else next(iter(spec.items()))
            cls = WRAPPERS[name]
            specs.append({f"{cls.__module__}.{cls.__name__}": dict(kwargs or {})})
        out["env_wrapper"] = specs
    noise = out.pop("action_noise", None)
    if noise:
        out["noise_type"] = noise.get("type", "normal")
        out["noise_std"] = float(noise.get("sigma", 0.1))
    return out


def zoo_hyperparams(algo: str, path: str | Path | None = None) -> dict[str, dict[str, Any]]:
    """``{env id or "default": zoo entry}`` for every entry of ``train/hyperparams/<algo>.yml``."""
    path = Path(path) if path else HYPERPARAMS_DIR / f"{algo}.yml"
    table = yaml.safe_load(path.read_text()) or {}
    return {env_id: to_zoo(load_hyperparams(algo, env_id, path)) for env_id in table}
