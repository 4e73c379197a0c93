"""Every command-line script turns a bad argument into one line naming it and exit status 2
(:mod:`impedance_envs._cli`), writes nothing for it, and keeps tracebacks for real bugs."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import pytest

from impedance_envs._cli import EXTEND, REMAINDER, UsageError, at_least, blame, given_fields, output_dir, parse, run_cli

REPO = Path(__file__).resolve().parents[1]


def _exit2(main, argv, capsys, *words):
    """``main(argv)`` exits with status 2; the last stderr line names ``words``; returns that line."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2, info.value
    err = capsys.readouterr().err.strip().splitlines()
    assert err, "no message"
    line = err[-1]
    assert "error:" in line and "Traceback" not in "\n".join(err), err
    for w in words:
        assert w in line, (w, line)
    return line


# --- the shared mechanism ------------------------------------------------------------------------------


def test_usage_error_is_one_line_exit_2_and_removes_what_it_created(tmp_path, capsys):
    existing = tmp_path / "existing"
    existing.mkdir()
    parser = argparse.ArgumentParser(prog="tool")
    parser.add_argument("--out")

    def body(args):
        output_dir(existing, "--out")
        output_dir(Path(args.out) / "deeper", "--out")
        (Path(args.out) / "deeper" / "half.json").write_text("{}")
        raise UsageError("--thing 3: must be\nbelow 2")

    with pytest.raises(SystemExit) as info:
        run_cli(parser, body, ["--out", str(tmp_path / "new")])
    assert info.value.code == 2
    assert capsys.readouterr().err == "tool: error: --thing 3: must be below 2\n"
    assert not (tmp_path / "new").exists() and existing.is_dir()


def test_real_bugs_keep_their_traceback(tmp_path):
    parser = argparse.ArgumentParser(prog="tool")

    def body(args):
        output_dir(tmp_path / "kept", "--out")
        raise ZeroDivisionError("a bug")

    with pytest.raises(ZeroDivisionError):
        run_cli(parser, body, [])
    assert (tmp_path / "kept").is_dir()  # evidence of a crash is not removed


def test_blame_names_the_argument_and_output_dir_refuses_a_file(tmp_path):
    with pytest.raises(UsageError, match=r"^--env-kwargs: duration must be > 0"):
        with blame("--env-kwargs"):
            raise ValueError("duration must be > 0")
    with pytest.raises(KeyError):
        with blame("--env-kwargs"):
            raise KeyError("not a usage error")
    (tmp_path / "file").write_text("")
    with pytest.raises(UsageError, match="--out .*cannot create"):
        output_dir(tmp_path / "file" / "sub", "--out")


@dataclass
class _Tool:
    """A tool."""

    env: str
    """an id"""
    hp: Annotated[list[str], EXTEND] = field(default_factory=list)
    """overrides"""
    n: Annotated[int, at_least(1)] = 3
    """a count"""
    algo: Literal["a", "b"] = "a"
    """a choice"""
    bar: bool = True
    """a switch"""
    rest: Annotated[list[str], REMAINDER] = field(default_factory=list)
    """passed on"""


def test_dataclass_cli_lists_remainder_and_given_fields():
    argv = ["--env", "x", "--hp", "a=1", "b=2", "--no-bar", "--hp", "c", "--rest", "--hp", "z", "--n", "0"]
    assert parse(_Tool, argv) == _Tool(env="x", hp=["a=1", "b=2", "c"], bar=False, rest=["--hp", "z", "--n", "0"])
    assert given_fields(_Tool, argv) == {"env", "hp", "bar", "rest"}
    assert parse(_Tool, ["--env=y", "--n", "4", "--algo", "b"]) == _Tool(env="y", n=4, algo="b")


@pytest.mark.parametrize("argv, line", [
    (["--env", "x", "--n", "0"], "--n: expected an integer >= 1, got 0"),
    (["--env", "x", "--n", "two"], "--n: expected an integer >= 1, got 'two'"),
    (["--env", "x", "--algo", "c"], "--algo: invalid choice 'c' (choose from a, b)"),
    ([], "the following arguments are required: --env"),
    (["--env", "x", "--zz", "1"], "unrecognized arguments: --zz 1"),
])
def test_dataclass_cli_parse_errors_are_one_line_naming_the_flag(capsys, argv, line):
    def body(args):
        raise AssertionError("not reached")

    with pytest.raises(SystemExit) as info:
        run_cli(_Tool, body, argv)
    assert info.value.code == 2
    assert capsys.readouterr().err == f"python -m {_Tool.__module__}: error: {line}\n"


# --- train.train ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("extra, words", [
    (["--hp", "nosuchkey=1"], ["--hp nosuchkey=1", "no hyperparameter 'nosuchkey'"]),
    (["--hp", "n_steps=-5"], ["--hp n_steps=-5", "integer >= 1"]),
    (["--hp", "gamma=2"], ["--hp gamma=2"]),
    (["--hp", "learning_rate=abc"], ["--hp learning_rate=abc"]),
    (["--hp", "novalue"], ["--hp", "key=value"]),
    (["--hyperparams", "no/such.yml"], ["--hyperparams", "no such file"]),
    (["--env", "NoSuchEnv-v0"], ["--env NoSuchEnv-v0"]),
    (["--total-timesteps", "0"], ["--total-timesteps"]),
    (["--env", "impedance_envs/GripperGrasp-v0", "--hp", "env_kwargs={duration: -1}", "n_envs=1"], ["duration"]),
    (["--env", "Pendulum-v1", "--vectorization", "batched"], ["--vectorization batched"]),
    (["--env", "CartPole-v1", "--algo", "sac"], ["--algo sac", "Box", "Discrete"]),
    (["--algo", "dqn"], ["--algo", "dqn"]),
    (["--seed", "x"], ["--seed", "'x'"]),
    (["--no-such-flag"], ["--no-such-flag"]),
])
def test_train_bad_arguments(tmp_path, capsys, extra, words):
    from train.train import main

    run_dir = tmp_path / "runs" / "x"
    argv = ["--env", "Pendulum-v1", "--run-dir", str(run_dir), "--no-progress-bar", *extra]
    _exit2(main, argv, capsys, *words)
    assert not (tmp_path / "runs").exists()


def test_train_blames_the_hyperparameter_whose_value_sb3_refuses(tmp_path, capsys):
    """SB3 refuses batch_size=1 by assertion while building PPO: the --hp item is named (a build without it
    succeeds); a YAML file with the same value is named as the file."""
    from train.train import main

    base = ["--env", "Pendulum-v1", "--no-progress-bar", "--total-timesteps", "64"]
    _exit2(main, [*base, "--run-dir", str(tmp_path / "a"), "--hp", "n_envs=1", "batch_size=1"], capsys,
           "--hp batch_size=1", "batch_size")
    yml = tmp_path / "hp.yml"
    yml.write_text("default:\n  n_envs: 1\n  n_steps: 64\n  batch_size: 1\n")
    _exit2(main, [*base, "--run-dir", str(tmp_path / "b"), "--hyperparams", str(yml)], capsys,
           f"--hyperparams {yml}", "batch_size")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_train_error_not_caused_by_hyperparameters_keeps_its_traceback(tmp_path, monkeypatch):
    """A TypeError raised while the model is built that no hyperparameter value causes (here: the env factory
    itself fails) is a bug: it propagates, it is not reported as a usage error."""
    import train.train as tt

    def broken(*args, **kwargs):
        raise TypeError("a bug in the env factory")

    monkeypatch.setattr(tt, "make_vec_env", broken)
    with pytest.raises(TypeError, match="a bug in the env factory"):
        tt.main(["--env", "Pendulum-v1", "--no-progress-bar", "--run-dir", str(tmp_path / "r"),
                 "--hp", "n_envs=1"])
    assert not (tmp_path / "r").exists()


def test_train_bad_resume(tmp_path, capsys):
    from train.train import main

    _exit2(main, ["--resume", str(tmp_path / "nothing")], capsys, "--resume", "no config.yaml")


def test_train_cli_in_a_subprocess_leaves_no_run_dir(tmp_path):
    out = subprocess.run([sys.executable, "-m", "train.train", "--env", "Pendulum-v1", "--hp", "nosuchkey=1"],
                         cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(REPO)}, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 2, out.stderr
    assert out.stderr.strip().count("\n") == 0 and "--hp nosuchkey=1" in out.stderr, out.stderr
    assert not (tmp_path / "runs").exists()


# --- eval.compare --------------------------------------------------------------------------------------


@pytest.mark.parametrize("objects, words", [
    ("[]", ["--objects", "non-empty"]),
    ("[null, 5]", ["--objects", "entry 1"]),
    ("[{", ["--objects", "not valid JSON"]),
    ('[{"target_force": -3}]', ["--objects", "entry 0", "target_force"]),
    ('[{"nosuchoption": 1}]', ["--objects", "entry 0", "nosuchoption"]),
    ("{}", ["--objects", "JSON list"]),
])
def test_compare_bad_objects(tmp_path, capsys, objects, words):
    from eval.compare import main

    path = tmp_path / "objects.json"
    path.write_text(objects)
    out = tmp_path / "report"
    _exit2(main, ["--env", "impedance_envs/GripperGrasp-v0", "--policies", "analog", "--objects", str(path),
                  "--out", str(out)], capsys, *words)
    assert not out.exists()


@pytest.mark.parametrize("extra, words", [
    (["--n-objects", "0"], ["--n-objects"]),
    (["--episodes", "0"], ["--episodes"]),
    (["--objects", "missing.json"], ["--objects", "cannot read"]),
    (["--reference", "nobody"], ["--reference nobody"]),
    (["--env-kwargs", "[1, 2]"], ["--env-kwargs"]),
    (["--env-kwargs", "{hardware: maybe}"], ["--env-kwargs", "hardware"]),
    (["--policies", "nosuch.zip"], ["--policies nosuch.zip"]),
])
def test_compare_bad_arguments(tmp_path, capsys, extra, words):
    from eval.compare import main

    out = tmp_path / "report"
    argv = ["--env", "impedance_envs/GripperGrasp-v0", "--policies", "analog", "--out", str(out), *extra]
    if extra[0] == "--policies":
        argv = ["--env", "impedance_envs/GripperGrasp-v0", "--out", str(out), *extra]
    _exit2(main, argv, capsys, *words)
    assert not out.exists()


def test_compare_unknown_env(tmp_path, capsys):
    from eval.compare import main

    _exit2(main, ["--env", "NoSuch-v0", "--policies", "analog", "--out", str(tmp_path / "r")], capsys,
           "--env NoSuch-v0")


# --- reproductions, benchmarks, ship, sweep --------------------------------------------------------------


@pytest.mark.parametrize("module", ["eval.reproduce_brown1985", "eval.reproduce_kazerooni1988"])
def test_reproductions_refuse_an_unusable_out(tmp_path, capsys, module):
    main = __import__(module, fromlist=["main"]).main
    (tmp_path / "file").write_text("")
    _exit2(main, ["--out", str(tmp_path / "file" / "out")], capsys, "--out", "cannot create")


@pytest.mark.parametrize("module, argv, word", [
    ("benchmarks.bench_gripper_envs", ["--steps", "0"], "--steps"),
    ("benchmarks.bench_gripper_envs", ["--batch-steps", "1"], "--batch-steps"),
    ("benchmarks.bench_rcc", ["--steps", "-3"], "--steps"),
    ("benchmarks.bench_gripper_core", ["--repeat", "x"], "--repeat"),
])
def test_benchmarks_bad_arguments(capsys, module, argv, word):
    main = __import__(module, fromlist=["main"]).main
    _exit2(main, argv, capsys, word)


@pytest.mark.parametrize("module", ["benchmarks.bench_gripper_core", "benchmarks.bench_gripper_envs",
                                    "benchmarks.bench_rcc"])
def test_benchmark_json_must_be_a_file(tmp_path, capsys, module):
    main = __import__(module, fromlist=["main"]).main
    _exit2(main, ["--json", str(tmp_path)], capsys, "--json", "directory")


def test_ship_bad_arguments(tmp_path, capsys):
    from agents.ship import main

    _exit2(main, [str(tmp_path)], capsys, "no config.yaml")
    _exit2(main, [], capsys, "run")
    _exit2(main, ["--readme", str(tmp_path)], capsys, "--readme", "results.json")
    (tmp_path / "config.yaml").write_text(json.dumps({"args": {"env": "Pendulum-v1"}}))
    _exit2(main, [str(tmp_path), "--model", "final", "--zoo", str(tmp_path / "zoo")], capsys, "--model final")
    assert not (tmp_path / "zoo").exists()


@pytest.mark.parametrize("argv, word", [
    (["--env", "NoSuch-v0"], "--env NoSuch-v0"),
    (["--env", "Pendulum-v1", "--n-trials", "0"], "--n-trials"),
    (["--env", "Pendulum-v1", "--seeds"], "--seeds"),
    (["--env", "Pendulum-v1", "--train-args", "--hp", "nokey=1"], "--hp nokey=1"),
    (["--env", "Pendulum-v1", "--storage", "nosuchdb://x"], "--storage"),
])
def test_sweep_bad_arguments(tmp_path, capsys, argv, word):
    pytest.importorskip("optuna", reason="train.sweep needs the [sweep] extra (optuna)")
    from train.sweep import main

    _exit2(main, ["--sweep-dir", str(tmp_path / "sweep"), *argv], capsys, word)
    assert not (tmp_path / "sweep").exists()


@pytest.mark.parametrize("module, argv, words", [
    ("eval.tune", ["--env", "impedance_envs/NoSuch-v0"], ("--env", "no composite score")),
    ("eval.tune", ["--env", "impedance_envs/GripperGrasp-v0", "--first-seed", "4999990"], ("--first-seed",)),
    ("eval.tune", ["--env", "impedance_envs/GripperGrasp-v0", "--popsize", "1"], ("--popsize",)),
    ("eval.oracle", ["--env", "impedance_envs/GripperGrasp-v0", "--switch-range", "0.5", "0.2"], ("--switch-range",)),
    ("eval.oracle", ["--env", "impedance_envs/GripperGrasp-v0", "--n-objects", "0"], ("--n-objects",)),
])
def test_tune_and_oracle_bad_arguments(tmp_path, capsys, module, argv, words):
    main = __import__(module, fromlist=["main"]).main
    out = tmp_path / "new" / "o.json"
    _exit2(main, argv + ["--out", str(out)], capsys, *words)
    assert not (tmp_path / "new").exists()
