"""Checkpoints that survive SIGKILL and refuse to load into the wrong run.

Layout of a run directory (``runs/<name>/``)::

    config.yaml  command.txt  versions.yaml      what, how and with which packages
    tb/                                          TensorBoard
    checkpoints/LATEST                           name of the newest complete checkpoint
    checkpoints/step_000004096/
        model.zip            SB3 zip: parameters, optimizers, step counter, last observation
        vecnormalize.pkl     observation / reward running statistics (+ their return accumulator)
        replay_buffer.pkl    SAC / TD3 only
        env_state.pkl        the (unnormalized) VecEnv itself with its wrappers (VecMonitor), pickled, if it
                             can be: the envs' states and RNGs, so a resume continues the same episodes
        state.pkl            python / numpy / torch RNG states, callback state, RecurrentPPO's LSTM states
        MANIFEST.json        step, env, algo, config + hash, sha256 of every file above

A checkpoint is written into ``step_N.tmp/`` and renamed into place (``os.replace``) only once every file
and the manifest are on disk; ``LATEST`` is then replaced atomically. A kill at any instant leaves either the
previous or the new checkpoint as ``LATEST``, never a half-written one.

Checkpoints are taken at rollout boundaries (``on_rollout_start``: after the previous gradient update and
before the next environment step), so resuming continues the same sequence of updates: with the env state
pickled, a resumed run is bit-identical to an uninterrupted one (tests/test_train.py checks this).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
import random
import shutil
from pathlib import Path
from typing import Any

import numpy as np

MANIFEST = "MANIFEST.json"
LATEST = "LATEST"
FORMAT_VERSION = 1


class CheckpointError(RuntimeError):
    """A checkpoint that must not be loaded: missing, corrupt, or written by a different run."""


def sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def config_hash(identity: dict[str, Any]) -> str:
    """Hash of the part of a run's config that defines what is being trained."""
    blob = json.dumps(identity, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_bytes(path: Path, data: bytes) -> None:
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def atomic_write_text(path: str | Path, text: str) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    _write_bytes(tmp, text.encode())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def rng_state() -> dict[str, Any]:
    import torch

    return {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state()}


def set_rng_state(state: dict[str, Any]) -> None:
    import torch

    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])


def _env_tree(venv) -> tuple:
    """``venv`` as a picklable tree: each SB3 ``VecEnvWrapper`` (e.g. the ``VecMonitor`` over a batched env)
    as (class, its state without the inner env and without ``class_attributes``, the inner tree), the innermost
    VecEnv as itself. ``VecEnvWrapper.class_attributes`` holds ``inspect.getmembers`` of the class, which
    includes the ABC's ``_abc_impl`` that no pickler can serialize, so a wrapped env would not pickle as is."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    if isinstance(venv, VecEnvWrapper):
        state = {k: v for k, v in venv.__dict__.items() if k not in ("venv", "class_attributes")}
        return ("wrapper", type(venv), state, _env_tree(venv.venv))
    return ("env", venv)


def _env_from_tree(tree: tuple):
    """Inverse of :func:`_env_tree`."""
    import inspect

    if not isinstance(tree, tuple):  # written before the tree: the VecEnv itself
        return tree
    if tree[0] == "env":
        return tree[1]
    _, cls, state, inner = tree
    venv = cls.__new__(cls)
    venv.__dict__.update(state)
    venv.venv = _env_from_tree(inner)
    venv.class_attributes = dict(inspect.getmembers(cls))
    return venv


def _lstm_states_copy(states, device=None):
    """A detached copy of sb3-contrib's ``RNNStates`` (actor and critic (h, c) tensors), on ``device``."""
    return type(states)(*(tuple(t.detach().clone().to(device or t.device) for t in pair) for pair in states))


def save_checkpoint(
    ckpt_root: str | Path,
    model,
    identity: dict[str, Any],
    extra_state: dict[str, Any] | None = None,
    keep: int = 2,
) -> Path:
    """Write a checkpoint of ``model`` (with its VecNormalize, replay buffer, env, RNG) and make it LATEST."""
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

    ckpt_root = Path(ckpt_root)
    ckpt_root.mkdir(parents=True, exist_ok=True)
    step = int(model.num_timesteps)
    name = f"step_{step:012d}"
    final = ckpt_root / name
    tmp = ckpt_root / (name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()

    model.save(tmp / "model.zip")
    vecnorm = model.get_vec_normalize_env()
    state: dict[str, Any] = {"rng": rng_state(), "extra": extra_state or {}, "vecnorm_returns": None}
    if getattr(model, "_last_lstm_states", None) is not None:
        # RecurrentPPO's hidden states of the envs' running episodes: not in its zip (_setup_model zeroes them)
        state["lstm_states"] = _lstm_states_copy(model._last_lstm_states)
    if vecnorm is not None:
        _write_bytes(tmp / "vecnormalize.pkl", pickle.dumps(vecnorm))
        state["vecnorm_returns"] = np.array(vecnorm.returns, copy=True)
        raw_env = vecnorm.venv
    else:
        raw_env = model.get_env()
    if isinstance(model, OffPolicyAlgorithm):
        model.save_replay_buffer(tmp / "replay_buffer.pkl")
    try:
        import cloudpickle

        buf = io.BytesIO()
        cloudpickle.dump(_env_tree(raw_env), buf)
        _write_bytes(tmp / "env_state.pkl", buf.getvalue())
    except Exception as exc:  # an env that does not pickle: resume then re-seeds the envs (not bit-exact)
        state["env_state_error"] = f"{type(exc).__name__}: {exc}"
    _write_bytes(tmp / "state.pkl", pickle.dumps(state))

    manifest = {
        "format": FORMAT_VERSION,
        "step": step,
        "env_id": identity.get("env_id"),
        "algo": identity.get("algo"),
        "config_hash": config_hash(identity),
        "config": identity,
        "files": {p.name: sha256(p) for p in sorted(tmp.iterdir())},
    }
    _write_bytes(tmp / MANIFEST, json.dumps(manifest, indent=1, default=str).encode())
    _fsync_dir(tmp)
    if final.exists():  # re-checkpoint at the same step (e.g. final == last periodic)
        shutil.rmtree(final)
    os.replace(tmp, final)
    _fsync_dir(ckpt_root)
    atomic_write_text(ckpt_root / LATEST, name + "\n")

    done = sorted(p for p in ckpt_root.glob("step_*") if p.is_dir() and not p.name.endswith(".tmp"))
    for old in done[:-keep] if keep > 0 else []:
        if old != final:
            shutil.rmtree(old, ignore_errors=True)
    return final


def latest_checkpoint(ckpt_root: str | Path) -> Path:
    ckpt_root = Path(ckpt_root)
    latest = ckpt_root / LATEST
    if not latest.exists():
        raise CheckpointError(f"no checkpoint in {ckpt_root} (no {LATEST} file): nothing to resume")
    path = ckpt_root / latest.read_text().strip()
    if not path.is_dir():
        raise CheckpointError(f"{latest} names {path.name}, which does not exist")
    return path


def verify_checkpoint(path: str | Path, identity: dict[str, Any]) -> dict[str, Any]:
    """The manifest of checkpoint ``path`` if its files are intact and it belongs to ``identity``.

    Raises :class:`CheckpointError` naming the first thing that is wrong: a missing or unreadable
    manifest, a file whose sha256 differs, a different format, env id, algorithm, or config field.
    """
    path = Path(path)
    try:
        manifest = json.loads((path / MANIFEST).read_text())
    except (OSError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {path}: unreadable {MANIFEST} ({exc})") from exc
    if manifest.get("format") != FORMAT_VERSION:
        raise CheckpointError(f"checkpoint {path}: format {manifest.get('format')} != {FORMAT_VERSION}")
    for fname, digest in manifest["files"].items():
        fpath = path / fname
        if not fpath.exists():
            raise CheckpointError(f"checkpoint {path}: file {fname} listed in the manifest is missing")
        actual = sha256(fpath)
        if actual != digest:
            raise CheckpointError(
                f"checkpoint {path}: {fname} is corrupt (sha256 {actual[:12]}... != manifest {digest[:12]}...)"
            )
    for key in ("env_id", "algo"):
        if manifest.get(key) != identity.get(key):
            raise CheckpointError(
                f"checkpoint {path} was written for {key}={manifest.get(key)!r}, this run has {identity.get(key)!r}"
            )
    if manifest["config_hash"] != config_hash(identity):
        diffs = describe_mismatch(manifest.get("config", {}), identity)
        raise CheckpointError(f"checkpoint {path} belongs to a different config: {diffs}")
    return manifest


def describe_mismatch(saved: dict[str, Any], current: dict[str, Any], prefix: str = "") -> str:
    """``field: checkpoint=.. run=..`` for every differing (nested) field."""
    out = []
    for key in sorted(set(saved) | set(current)):
        a, b = saved.get(key, "<absent>"), current.get(key, "<absent>")
        if isinstance(a, dict) and isinstance(b, dict):
            sub = describe_mismatch(a, b, prefix + key + ".")
            if sub:
                out.append(sub)
        elif json.dumps(a, sort_keys=True, default=str) != json.dumps(b, sort_keys=True, default=str):
            out.append(f"{prefix}{key}: checkpoint={a!r} run={b!r}")
    return "; ".join(out)


def load_checkpoint(path: str | Path, identity: dict[str, Any], algo_cls, make_env, device: str = "cpu"):
    """Rebuild ``(model, extra_state, exact)`` from a verified checkpoint.

    ``make_env()`` builds a fresh unnormalized VecEnv; it is used only when the env state was not picklable
    or was pickled by a version of the envs that this one cannot restore (:class:`StateVersionError`), in which
    case ``exact`` is False and training continues from freshly reset envs (the model, optimizer,
    buffers, statistics and step counter are still those of the checkpoint).
    """
    path = Path(path)
    manifest = verify_checkpoint(path, identity)
    with open(path / "state.pkl", "rb") as f:
        state = pickle.load(f)

    exact = (path / "env_state.pkl").exists()
    venv = None
    if exact:
        import cloudpickle

        from impedance_envs._validation import StateVersionError

        try:
            with open(path / "env_state.pkl", "rb") as f:
                venv = _env_from_tree(cloudpickle.load(f))
        except StateVersionError as exc:  # saved by another version of the envs: the model still resumes
            print(f"resume: {path.name}'s env state cannot be restored by this version ({exc})")
            exact = False
    if venv is None:
        venv = make_env()
    env = venv
    if (path / "vecnormalize.pkl").exists():
        with open(path / "vecnormalize.pkl", "rb") as f:
            env = pickle.load(f)
        env.set_venv(venv)
        if exact and state.get("vecnorm_returns") is not None:
            env.returns = state["vecnorm_returns"]
    # force_reset=False keeps the saved last observation, which matches the restored env state.
    model = algo_cls.load(path / "model.zip", env=env, device=device, force_reset=not exact)
    if (path / "replay_buffer.pkl").exists():
        model.load_replay_buffer(path / "replay_buffer.pkl")
    if not exact:
        model._last_obs = None  # learn() resets the envs
    elif state.get("lstm_states") is not None:
        model._last_lstm_states = _lstm_states_copy(state["lstm_states"], model.device)
    if model.num_timesteps != manifest["step"]:
        raise CheckpointError(f"checkpoint {path}: model step {model.num_timesteps} != manifest {manifest['step']}")
    set_rng_state(state["rng"])  # last: building the policy above drew from torch's RNG
    return model, state.get("extra", {}), exact
