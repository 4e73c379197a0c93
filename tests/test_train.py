"""train/: smoke runs of each algorithm, kill -9 and resume, exact continuation, refused checkpoints.

Everything runs on Pendulum-v1 with tiny step counts and small networks, so it tests the machinery, not
learning. The gripper ids get the same treatment through ``--env`` (see tests/test_eval.py for the baselines).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
import yaml

from train import checkpoint as ckpt
from train.hyperparams import load_hyperparams, parse_policy_kwargs, split_hyperparams
from train.train import algo_class, parse_args, train

REPO = Path(__file__).resolve().parents[1]
TINY = {
    "ppo": ["--n-envs", "2", "--hp", "n_steps=64", "batch_size=64", "n_epochs=2", "policy_kwargs={net_arch: [16]}"],
    "sac": ["--hp", "learning_starts=64", "buffer_size=2000", "batch_size=32", "policy_kwargs={net_arch: [16]}"],
    "td3": ["--hp", "learning_starts=64", "buffer_size=2000", "batch_size=32", "policy_kwargs={net_arch: [16]}"],
}


def _run(algo: str, run_dir: Path, *extra: str):
    argv = ["--env", "Pendulum-v1", "--algo", algo, "--run-dir", str(run_dir), "--no-progress-bar", *extra, *TINY[algo]]
    args, given = parse_args(argv)
    return train(args, given, argv)


def _params_equal(a, b) -> bool:
    sa, sb = a.policy.state_dict(), b.policy.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_smoke_training_writes_a_reproducible_run(tmp_path, algo):
    model = _run(algo, tmp_path, "--total-timesteps", "256", "--checkpoint-freq", "64", "--eval-freq", "128",
                 "--eval-episodes", "1")
    assert model.num_timesteps == 256
    for name in ("config.yaml", "command.txt", "versions.yaml", "final.zip", "best.zip"):
        assert (tmp_path / name).exists(), name
    config = yaml.safe_load((tmp_path / "config.yaml").read_text())
    assert config["args"]["seed"] == 0 and config["args"]["algo"] == algo
    assert "Stable-Baselines3" in yaml.safe_load((tmp_path / "versions.yaml").read_text())["sb3_system_info"]
    assert "--algo " + algo in (tmp_path / "command.txt").read_text()
    manifest = ckpt.verify_checkpoint(ckpt.latest_checkpoint(tmp_path / "checkpoints"),
                                      __import__("train.train").train.identity_of(config))
    assert manifest["step"] == 256
    assert ("replay_buffer.pkl" in manifest["files"]) == (algo != "ppo")
    assert any((tmp_path / "tb").rglob("events.out.tfevents*"))


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_resume_continues_bit_identically(tmp_path, algo):
    """Resuming from the first checkpoint gives the same parameters as never having stopped."""
    full = _run(algo, tmp_path / "a", "--total-timesteps", "256", "--checkpoint-freq", "128",
                "--keep-checkpoints", "5", "--hp", "normalize=true")
    first = sorted((tmp_path / "a" / "checkpoints").glob("step_*"))[0]
    assert ckpt.verify_checkpoint(first, _identity(tmp_path / "a"))["step"] < 256
    (tmp_path / "b" / "checkpoints").mkdir(parents=True)
    shutil.copy(tmp_path / "a" / "config.yaml", tmp_path / "b" / "config.yaml")
    shutil.copytree(first, tmp_path / "b" / "checkpoints" / first.name)
    (tmp_path / "b" / "checkpoints" / ckpt.LATEST).write_text(first.name)
    args, given = parse_args(["--resume", str(tmp_path / "b"), "--no-progress-bar"])
    resumed = train(args, given)
    assert resumed.num_timesteps == full.num_timesteps == 256
    assert _params_equal(full, resumed)


def _identity(run_dir: Path):
    from train.train import identity_of

    return identity_of(yaml.safe_load((run_dir / "config.yaml").read_text()))


def test_sigkill_then_resume_restores_the_checkpoint(tmp_path):
    run_dir = tmp_path / "run"
    cmd = [sys.executable, "-m", "train.train", "--env", "Pendulum-v1", "--algo", "ppo", "--run-dir", str(run_dir),
           "--total-timesteps", "100000000", "--checkpoint-freq", "128", "--no-progress-bar", *TINY["ppo"]]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 240
        while not (run_dir / "checkpoints" / ckpt.LATEST).exists():
            assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
            assert time.monotonic() < deadline, "no checkpoint was written"
            time.sleep(0.05)
        time.sleep(0.3)  # let it get somewhere past the checkpoint
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL

    path = ckpt.latest_checkpoint(run_dir / "checkpoints")
    step = ckpt.verify_checkpoint(path, _identity(run_dir))["step"]
    saved = algo_class("ppo").load(path / "model.zip", device="cpu")
    # Resume to exactly the checkpoint's step: the rebuilt model must be the checkpoint's.
    args, given = parse_args(["--resume", str(run_dir), "--total-timesteps", str(step), "--no-progress-bar"])
    resumed = train(args, given)
    assert resumed.num_timesteps == step
    assert _params_equal(saved, resumed)
    opt_a, opt_b = saved.policy.optimizer.state_dict(), resumed.policy.optimizer.state_dict()
    assert all(torch.equal(opt_a["state"][k]["exp_avg"], opt_b["state"][k]["exp_avg"]) for k in opt_a["state"])
    # ... and it trains on from there.
    args, given = parse_args(["--resume", str(run_dir), "--total-timesteps", str(step + 128), "--no-progress-bar"])
    assert train(args, given).num_timesteps == step + 128


def test_corrupt_or_foreign_checkpoint_is_refused(tmp_path):
    _run("ppo", tmp_path / "a", "--total-timesteps", "128", "--checkpoint-freq", "128")
    _run("ppo", tmp_path / "b", "--total-timesteps", "128", "--checkpoint-freq", "128", "--seed", "1")

    # A checkpoint of run b dropped into run a: same env and algo, different seed.
    foreign = ckpt.latest_checkpoint(tmp_path / "b" / "checkpoints")
    (tmp_path / "c" / "checkpoints").mkdir(parents=True)
    shutil.copy(tmp_path / "a" / "config.yaml", tmp_path / "c" / "config.yaml")
    shutil.copytree(foreign, tmp_path / "c" / "checkpoints" / foreign.name)
    (tmp_path / "c" / "checkpoints" / ckpt.LATEST).write_text(foreign.name)
    with pytest.raises(ckpt.CheckpointError, match="seed: checkpoint=1 run=0"):
        train(*parse_args(["--resume", str(tmp_path / "c"), "--no-progress-bar"]))

    # A flipped byte in the model.
    model_zip = ckpt.latest_checkpoint(tmp_path / "a" / "checkpoints") / "model.zip"
    data = bytearray(model_zip.read_bytes())
    data[len(data) // 2] ^= 0xFF
    model_zip.write_bytes(bytes(data))
    with pytest.raises(ckpt.CheckpointError, match="model.zip is corrupt"):
        train(*parse_args(["--resume", str(tmp_path / "a"), "--no-progress-bar"]))

    # The command line contradicting the run (a different algorithm) is refused before loading anything.
    with pytest.raises(SystemExit, match="algo: run='ppo' command line='sac'"):
        train(*parse_args(["--resume", str(tmp_path / "b"), "--algo", "sac", "--no-progress-bar"]))

    # The CLI turns a CheckpointError into a message and a non-zero exit.
    out = subprocess.run([sys.executable, "-m", "train.train", "--resume", str(tmp_path / "a")], cwd=REPO,
                         env={**os.environ, "PYTHONPATH": str(REPO)}, capture_output=True, text=True)
    assert out.returncode != 0 and "refusing to resume" in out.stderr and "model.zip is corrupt" in out.stderr


def test_hyperparams_are_parsed_structurally():
    for algo in ("ppo", "sac", "td3"):
        kwargs, meta = split_hyperparams(load_hyperparams(algo, "no-such-env"))
        assert meta["policy"] == "MlpPolicy"
    kw = parse_policy_kwargs({"net_arch": {"pi": [8], "vf": [4, 4]}, "activation_fn": "relu"})
    assert kw["activation_fn"] is torch.nn.ReLU and kw["net_arch"] == {"pi": [8], "vf": [4, 4]}
    with pytest.raises(ValueError, match="unknown"):
        parse_policy_kwargs({"activation_fn": "__import__('os').system('true')"})
    kwargs, _ = split_hyperparams({"learning_rate": "lin_1e-3"})
    assert kwargs["learning_rate"](0.5) == pytest.approx(5e-4)


def test_gripper_batched_run_resumes_from_its_checkpoint(tmp_path):
    """A batched gripper run resumes from its checkpoint: model, optimizer, statistics, step and RNG
    (bit-exact resume is tested with dummy vectorization)."""
    env_id = "impedance_envs/GripperGrasp-v0"
    argv = ["--env", env_id, "--algo", "ppo", "--run-dir", str(tmp_path), "--no-progress-bar", "--n-envs", "2",
            "--vectorization", "batched", "--total-timesteps", "128", "--checkpoint-freq", "64",
            "--hp", "n_steps=64", "batch_size=64", "n_epochs=1", "policy_kwargs={net_arch: [8]}"]
    first = train(*parse_args(argv))
    path = ckpt.latest_checkpoint(tmp_path / "checkpoints")
    args, given = parse_args(["--resume", str(tmp_path), "--total-timesteps", "128", "--no-progress-bar"])
    resumed = train(args, given)
    assert resumed.num_timesteps == first.num_timesteps == 128
    assert _params_equal(first, resumed)
    assert _params_equal(algo_class("ppo").load(path / "model.zip", device="cpu"), resumed)
    args, given = parse_args(["--resume", str(tmp_path), "--total-timesteps", "256", "--no-progress-bar"])
    assert train(args, given).num_timesteps == 256
