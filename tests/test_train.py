"""train/: smoke runs of each algorithm; resume from a mid-run checkpoint (dummy and batched vectorization,
PPO and SAC) and after kill -9, each continued run compared bit for bit with an uninterrupted one; refused
checkpoints.

Everything runs on Pendulum-v1 (and the batched GripperGrasp-v0) with tiny step counts and small networks, so
it tests the machinery, not learning (see tests/test_eval.py for the baselines).
"""

from __future__ import annotations

import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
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
    "recurrentppo": ["--n-envs", "2", "--hp", "n_steps=64", "batch_size=64", "n_epochs=2",
                     "policy_kwargs={lstm_hidden_size: 8, net_arch: [16]}", "learning_rate=0.0003", "init_action=null",
                     "wrappers=[]",
                     "env_kwargs={}"],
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


# --- exact resume: a run resumed from a MID-RUN checkpoint equals the uninterrupted run bit for bit ---------

#: short episodes, so that episode ends and resets (the envs' RNG) fall both before and after the checkpoint
SHORT_EPISODES = {"Pendulum-v1": "env_kwargs={max_episode_steps: 50}",
                  "impedance_envs/GripperGrasp-v0": "env_kwargs={duration: 0.05}"}


def _argv(env_id, algo, vectorization, run_dir, total, *extra):
    return ["--env", env_id, "--algo", algo, "--run-dir", str(run_dir), "--no-progress-bar", "--vectorization",
            vectorization, "--total-timesteps", str(total), *extra, *TINY[algo], "normalize=true",
            SHORT_EPISODES[env_id]]


def _assert_equal_tree(a, b, where: str) -> None:
    """Nested dicts / lists of tensors, arrays and scalars, equal bit for bit."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), where
        for k in a:
            _assert_equal_tree(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_equal_tree(x, y, f"{where}[{i}]")
    elif isinstance(a, torch.Tensor):
        assert torch.equal(a, b), where
    elif isinstance(a, np.ndarray):
        assert np.array_equal(a, b), where
    else:
        assert a == b, where


def _env_rng_states(model) -> list:
    """The bit-generator states of every training env (batched: the VectorEnv's per-row generators; dummy:
    each env's ``np_random``)."""
    env = model.get_env()
    while hasattr(env, "venv"):
        env = env.venv
    if hasattr(env, "_rngs"):  # the batched gripper env
        return [g.bit_generator.state for g in env._rngs]
    return [e.unwrapped.np_random.bit_generator.state for e in env.envs]


def _assert_same_training_state(a, b, run_a: Path, run_b: Path) -> None:
    assert a.num_timesteps == b.num_timesteps
    # parameters and optimizer state (SB3's get_parameters: the policy and every optimizer's state_dict)
    _assert_equal_tree(a.get_parameters(), b.get_parameters(), "parameters")
    # VecNormalize statistics and return accumulator
    va, vb = a.get_vec_normalize_env(), b.get_vec_normalize_env()
    assert (va is None) == (vb is None)
    for name in ("obs_rms", "ret_rms") if va is not None else ():
        ra, rb = getattr(va, name), getattr(vb, name)
        _assert_equal_tree([ra.mean, ra.var, ra.count], [rb.mean, rb.var, rb.count], name)
    if va is not None:
        _assert_equal_tree(va.returns, vb.returns, "vecnormalize.returns")
    # the envs: where they are (last observation) and their RNGs
    _assert_equal_tree(a._last_obs, b._last_obs, "last_obs")
    _assert_equal_tree(_env_rng_states(a), _env_rng_states(b), "env rng")
    if hasattr(a, "_last_lstm_states"):  # RecurrentPPO: the running episodes' hidden states
        _assert_equal_tree(list(a._last_lstm_states), list(b._last_lstm_states), "lstm_states")
    if hasattr(a, "replay_buffer"):
        for name in ("observations", "actions", "rewards", "next_observations", "dones", "pos", "full"):
            _assert_equal_tree(getattr(a.replay_buffer, name), getattr(b.replay_buffer, name), f"buffer.{name}")
    # python / numpy / torch RNG states saved with each run's final checkpoint
    states = []
    for run in (run_a, run_b):
        with open(ckpt.latest_checkpoint(run / "checkpoints") / "state.pkl", "rb") as f:
            states.append(pickle.load(f)["rng"])
    _assert_equal_tree(states[0], states[1], "rng")


def _resume_copy(src_run: Path, checkpoint: Path, dst_run: Path) -> None:
    """``dst_run``: the config of ``src_run`` and only ``checkpoint`` (as if the run had died right after it)."""
    (dst_run / "checkpoints").mkdir(parents=True)
    shutil.copy(src_run / "config.yaml", dst_run / "config.yaml")
    shutil.copytree(checkpoint, dst_run / "checkpoints" / checkpoint.name)
    (dst_run / "checkpoints" / ckpt.LATEST).write_text(checkpoint.name)


@pytest.mark.parametrize("algo,vectorization,env_id", [
    ("ppo", "dummy", "Pendulum-v1"), ("sac", "dummy", "Pendulum-v1"),
    ("ppo", "batched", "impedance_envs/GripperGrasp-v0"),
    ("recurrentppo", "dummy", "Pendulum-v1"), ("recurrentppo", "batched", "impedance_envs/GripperGrasp-v0"),
    # ~15 s on the shared machine (one batched-kernel call per SAC step): run with -m slow
    pytest.param("sac", "batched", "impedance_envs/GripperGrasp-v0", marks=pytest.mark.slow)])
def test_resume_from_a_mid_run_checkpoint_is_bit_exact(tmp_path, algo, vectorization, env_id):
    """Resumed at step 128 of 256 and trained on, the run ends exactly where the uninterrupted one does:
    parameters, optimizer state, VecNormalize statistics, env state and RNGs, replay buffer."""
    full = train(*parse_args(_argv(env_id, algo, vectorization, tmp_path / "a", 256, "--checkpoint-freq", "128",
                                   "--keep-checkpoints", "5")))
    mid = min((tmp_path / "a" / "checkpoints").glob("step_*"))
    assert ckpt.verify_checkpoint(mid, _identity(tmp_path / "a"))["step"] == 128
    assert (mid / "env_state.pkl").exists()  # the envs themselves are checkpointed (batched too)
    at_mid = algo_class(algo).load(mid / "model.zip", device="cpu")
    _resume_copy(tmp_path / "a", mid, tmp_path / "b")
    args, given = parse_args(["--resume", str(tmp_path / "b"), "--no-progress-bar"])
    resumed = train(args, given)
    assert resumed.num_timesteps == full.num_timesteps == 256
    assert not _params_equal(at_mid, resumed)  # it did train after the resume
    _assert_same_training_state(full, resumed, tmp_path / "a", tmp_path / "b")


def test_eval_of_a_batched_run_with_vec_wrappers_and_normalization(tmp_path):
    """The training-time evaluation (--eval-freq) of a run on the batched env with a vec wrapper and VecNormalize:
    the eval env (a DummyVecEnv of wrapped single envs) has a shorter wrapper chain than the training env, and
    SB3's sync_envs_normalization refused it at the first evaluation. Its statistics are the training env's."""
    import train.train as tt

    seen = []
    sync = tt._sync_normalization

    def spy(train_env, eval_env):
        sync(train_env, eval_env)
        seen.append((train_env.obs_rms.mean.copy(), eval_env.obs_rms.mean.copy()))

    tt._sync_normalization = spy
    try:
        train(*parse_args(_argv("impedance_envs/GripperGrasp-v0", "ppo", "batched", tmp_path / "r", 256,
                                "--eval-freq", "128", "--eval-episodes", "1", "--hp",
                                "wrappers=[{history: {length: 2}}]")))
    finally:
        tt._sync_normalization = sync
    assert len(seen) == 2 and all(np.array_equal(a, b) and a.shape == (40,) for a, b in seen)
    assert (tmp_path / "r" / "best.zip").exists()


def test_ars_resume_from_a_mid_run_checkpoint_is_bit_exact(tmp_path):
    """ARS on the batched gripper env (common objects, normalized observations, a linearly decaying step
    size), resumed at the checkpoint before its second of three updates, ends exactly where the uninterrupted
    run does -- search weights included (sb3_contrib's load alone leaves them at the zero policy) -- and its
    zip loads through agents.policies.load_agent (what eval.compare uses) with the same actions."""
    from agents.policies import load_agent

    def argv(run):  # one update: 2 x 2 candidates x 2 envs x 50 steps = 400 env steps
        return ["--env", "impedance_envs/GripperGrasp-v0", "--algo", "ars", "--run-dir", str(run),
                "--no-progress-bar", "--vectorization", "batched", "--n-envs", "2", "--total-timesteps", "1200",
                "--checkpoint-freq", "400", "--keep-checkpoints", "5", "--hp", "n_delta=2", "common_objects=true",
                "learning_rate=lin_0.05", "normalize={norm_obs: true, norm_reward: false}",
                "env_kwargs={duration: 0.05}"]

    full = train(*parse_args(argv(tmp_path / "a")))
    mid = min((tmp_path / "a" / "checkpoints").glob("step_*"))
    assert ckpt.verify_checkpoint(mid, _identity(tmp_path / "a"))["step"] == 400
    at_mid = algo_class("ars").load(mid / "model.zip", device="cpu")
    assert torch.equal(at_mid.weights, torch.nn.utils.parameters_to_vector(at_mid.policy.parameters()))
    assert torch.count_nonzero(at_mid.weights) > 0  # the first update moved w off the zero policy
    _resume_copy(tmp_path / "a", mid, tmp_path / "b")
    args, given = parse_args(["--resume", str(tmp_path / "b"), "--no-progress-bar"])
    resumed = train(args, given)
    assert resumed.num_timesteps == full.num_timesteps == 1200 and resumed._n_updates == full._n_updates == 3
    assert not _params_equal(at_mid, resumed)
    assert torch.equal(full.weights, resumed.weights)
    _assert_same_training_state(full, resumed, tmp_path / "a", tmp_path / "b")

    agent = load_agent(tmp_path / "a" / "final.zip")
    obs = np.random.default_rng(0).normal(size=(4, full.observation_space.shape[0])).astype(np.float32)
    expected, _ = full.predict(full.get_vec_normalize_env().normalize_obs(obs), deterministic=True)
    assert np.array_equal(agent.predict(obs)[0], expected)


def test_cmaes_resume_from_a_mid_run_checkpoint_is_bit_exact(tmp_path):
    """CMA-ES on the batched gripper env (all candidates of a generation on common objects, a linear schedule in
    the target force started at the tuned action), resumed at the checkpoint before its second of three
    generations, ends exactly where the uninterrupted run does: the search state (mean, step size, covariance,
    its own random generator) is saved with the model; the mean is the policy, and load_agent acts with it."""
    from agents.policies import load_agent

    def argv(run):  # one generation: 3 candidates x 2 envs x 50 steps = 300 env steps
        return ["--env", "impedance_envs/GripperGrasp-v0", "--algo", "cmaes", "--run-dir", str(run),
                "--no-progress-bar", "--vectorization", "batched", "--n-envs", "2", "--total-timesteps", "900",
                "--checkpoint-freq", "300", "--keep-checkpoints", "5", "--hp", "popsize=3", "sigma0=0.2",
                "init_action=tuned", "env_kwargs={duration: 0.05}",
                "wrappers=[{observation_subset: {keep: [target_force, time]}}]"]

    full = train(*parse_args(argv(tmp_path / "a")))
    mid = min((tmp_path / "a" / "checkpoints").glob("step_*"))
    assert ckpt.verify_checkpoint(mid, _identity(tmp_path / "a"))["step"] == 300
    at_mid = algo_class("cmaes").load(mid / "model.zip", device="cpu")
    assert at_mid.es is not None and at_mid.es.countiter == 1
    assert np.array_equal(at_mid.weights.numpy(), at_mid.es.mean.astype(np.float32))  # the policy: the search mean
    _resume_copy(tmp_path / "a", mid, tmp_path / "b")
    args, given = parse_args(["--resume", str(tmp_path / "b"), "--no-progress-bar"])
    resumed = train(args, given)
    assert resumed.num_timesteps == full.num_timesteps == 900 and resumed._n_updates == full._n_updates == 3
    assert not _params_equal(at_mid, resumed)
    assert torch.equal(full.weights, resumed.weights) and np.array_equal(full.es.C, resumed.es.C)
    assert full.es.sigma == resumed.es.sigma
    _assert_same_training_state(full, resumed, tmp_path / "a", tmp_path / "b")

    agent = load_agent(tmp_path / "a" / "final.zip")
    obs = np.array([[0.3, 0.0], [0.9, 0.5]], dtype=np.float32)
    expected, _ = full.predict(obs, deterministic=True)
    assert np.array_equal(agent.predict(obs)[0], expected)
    assert not np.array_equal(expected[0], expected[1])  # the schedule depends on what it observes


def _core_of(model):
    env = model.get_env()
    while not hasattr(env, "core"):
        env = env.venv
    return env.core


def test_resume_of_envs_pickled_by_another_version_reseeds_them_and_says_so(tmp_path, monkeypatch, capsys):
    """A checkpoint whose batched gripper envs were pickled by a version with another row layout: the model,
    its search state and the step count resume; the envs are rebuilt and re-seeded, and the run says why."""
    import pickle as pkl

    from impedance_envs._validation import StateVersionError
    from impedance_envs.gripper.envs.base import GripperCore

    argv = ["--env", "impedance_envs/GripperGrasp-v0", "--algo", "cmaes", "--run-dir", str(tmp_path / "a"),
            "--no-progress-bar", "--vectorization", "batched", "--n-envs", "2", "--total-timesteps", "600",
            "--checkpoint-freq", "300", "--keep-checkpoints", "5", "--hp", "popsize=3", "init_action=tuned",
            "env_kwargs={duration: 0.05}"]
    full = train(*parse_args(argv))
    restore = GripperCore.__setstate__

    def older(self, d):  # the state as a version with one row block fewer pickled it
        restore(self, {**d, "OFF": d["OFF"][:-1]})

    monkeypatch.setattr(GripperCore, "__setstate__", older)
    with pytest.raises(StateVersionError, match="row layout has .* blocks, this version's"):
        pkl.loads(pkl.dumps(_core_of(full)))
    mid = min((tmp_path / "a" / "checkpoints").glob("step_*"))
    _resume_copy(tmp_path / "a", mid, tmp_path / "b")
    capsys.readouterr()
    resumed = train(*parse_args(["--resume", str(tmp_path / "b"), "--no-progress-bar"]))
    out = capsys.readouterr().out
    assert "cannot be restored by this version" in out and "not bit-exact" in out
    assert resumed.num_timesteps == 600 and resumed._n_updates == 2


def test_cmaes_refuses_a_bad_population_or_step(tmp_path):
    from impedance_envs._cli import UsageError
    from train.train import build_model_or_blame, resolve_config

    for hp, match in ((["popsize=1"], "--hp popsize=1: popsize must be an integer >= 2"),
                      (["sigma0=-0.1"], "--hp sigma0=-0.1: sigma0 must be a finite number > 0"),
                      (["fixed_objects=true", "common_objects=false"], "fixed_objects needs common_objects"),
                      (["elitist=true"], "elitist needs fixed_objects"),
                      (["elitist=1", "fixed_objects=true"], "elitist must be true or false, got 1"),
                      (["fresh_noise=true"], "fresh_noise needs fixed_objects"),
                      (["fresh_noise=1", "fixed_objects=true"], "fresh_noise must be true or false, got 1"),
                      (["fixed_objects=2"], "fixed_objects must be true, false or a list of reset seeds, got 2"),
                      (["fixed_objects=[3, -1]"], "non-empty list of reset seeds .integers >= 0., got \\[3, -1\\]"),
                      (["fixed_objects=[3, 4, 5]"], "3 reset seeds for 2 envs and n_eval_episodes 2"),
                      (["fixed_objects=[3, 4]", "n_eval_episodes=4"], "2 reset seeds for 2 envs and "
                                                                       "n_eval_episodes 4")):
        config = resolve_config(parse_args(["--env", "impedance_envs/GripperGrasp-v0", "--algo", "cmaes", "--hp",
                                            "n_envs=2", *hp])[0])
        with pytest.raises(UsageError, match=match):
            build_model_or_blame(config, tmp_path)


def _identity(run_dir: Path):
    from train.train import identity_of

    return identity_of(yaml.safe_load((run_dir / "config.yaml").read_text()))


def test_sigkill_mid_run_then_resume_ends_where_an_uninterrupted_run_does(tmp_path):
    total = 1024  # the kill lands right after the first checkpoint (step 128), well before the end (asserted)
    run_dir = tmp_path / "killed"
    cmd = [sys.executable, "-m", "train.train",
           *_argv("Pendulum-v1", "ppo", "dummy", run_dir, total, "--checkpoint-freq", "128")]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 240
        while not (run_dir / "checkpoints" / ckpt.LATEST).exists():
            assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
            assert time.monotonic() < deadline, "no checkpoint was written"
            time.sleep(0.02)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not (run_dir / "final.zip").exists()
    step = ckpt.verify_checkpoint(ckpt.latest_checkpoint(run_dir / "checkpoints"), _identity(run_dir))["step"]
    assert 128 <= step < total  # killed after a checkpoint and before the end

    args, given = parse_args(["--resume", str(run_dir), "--no-progress-bar"])
    resumed = train(args, given)
    full = train(*parse_args(_argv("Pendulum-v1", "ppo", "dummy", tmp_path / "full", total,
                                   "--checkpoint-freq", "128")))
    assert resumed.num_timesteps == full.num_timesteps == total
    _assert_same_training_state(full, resumed, tmp_path / "full", run_dir)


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
