"""Train an SB3 agent (PPO, RecurrentPPO, SAC, TD3, ARS, CMA-ES) on any registered Gymnasium id, with exact resume.

    python -m train.train --env impedance_envs/GripperGrasp-v0 --algo ppo --seed 0
    python -m train.train --resume runs/GripperGrasp-v0_ppo_s0            # after a crash or kill -9
    python -m train.train --env Pendulum-v1 --algo sac --hp learning_rate=1e-3 --total-timesteps 2000

Read top to bottom: the arguments, the run directory, the envs, the model, the callback that checkpoints
and keeps the best model, and ``train()``. Hyperparameters come from ``train/hyperparams/<algo>.yml``
(see :mod:`train.hyperparams`); what a run used is saved beside it in ``config.yaml`` and a resume uses
that saved copy, never the (possibly edited) YAML.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import pickle
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml

from impedance_envs._cli import EXTEND, UsageError, blame, given_fields, output_dir, parse, run_cli
from train import checkpoint as ckpt
from train.envs import has_batched_adapter, make_vec_env
from train.hyperparams import (
    HYPERPARAMS_DIR,
    META_KEYS,
    load_hyperparams,
    make_action_noise,
    split_hyperparams,
)


#: The ``--algo`` names (:func:`algo_class` maps each to its class; agents.policies loads zips with them).
ALGOS = ("ppo", "recurrentppo", "sac", "td3", "ars", "cmaes")


@dataclass
class Args:
    """Train an SB3 agent (PPO, sb3-contrib's RecurrentPPO, SAC, TD3, ARS or CMA-ES) on a registered Gymnasium id,
    exact resume."""

    env: str = "Pendulum-v1"
    """registered Gymnasium id, e.g. impedance_envs/GripperGrasp-v0"""
    algo: Literal[ALGOS] = "ppo"
    """the algorithm: ppo, recurrentppo (sb3-contrib's LSTM PPO), sac, td3, ars (augmented random search, train.ars)
    or cmaes (CMA-ES, train.cmaes)"""
    seed: int = 0
    """seeds python, numpy, torch and env i with seed + i"""
    total_timesteps: int | None = None
    """env steps to train for (None: n_timesteps from the YAML)"""
    n_envs: int | None = None
    """parallel envs (None: n_envs from the YAML, else 1)"""
    vectorization: Literal["auto", "batched", "dummy", "subproc"] = "auto"
    """auto, batched (the env's own VectorEnv), dummy or subproc"""
    hyperparams: str | None = None
    """YAML file (None: train/hyperparams/<algo>.yml)"""
    hp: Annotated[list[str], EXTEND] = field(default_factory=list)
    """hyperparameter overrides key=value (value parsed as YAML), any number per flag"""
    run_dir: str | None = None
    """run directory (None: runs/<env-slug>_<algo>_s<seed>)"""
    resume: str | None = None
    """resume the run in this directory from its LATEST checkpoint"""
    checkpoint_freq: int = 10_000
    """env steps between checkpoints (taken at rollout boundaries)"""
    keep_checkpoints: int = 2
    """how many checkpoints to keep"""
    eval_freq: int = 0
    """env steps between evaluations for best.zip (0: off)"""
    eval_episodes: int = 5
    """episodes per evaluation"""
    eval_seed: int = 1_000_000
    """seed of the evaluation env (disjoint from training's seed + i)"""
    curve_freq: int = 0
    """env steps between held-out composite scores into curve.csv, the lowest kept as best_curve.zip (0: off;
    train.curve)"""
    curve_objects: int = 20
    """objects of the learning curve's fixed held-out set"""
    curve_seed: int = 2_000_000
    """first reset seed of the learning curve's objects"""
    torch_threads: int = 1
    """torch.set_num_threads (the machine is shared)"""
    progress_bar: bool = True
    """tqdm/rich progress bar"""
    verbose: int = 0
    """SB3 verbosity"""


#: Fields that define what is trained: a resume or a checkpoint must agree on all of them.
IDENTITY_FIELDS = ("env", "algo", "seed", "n_envs", "vectorization")
#: Fields a resume may change.
RESUMABLE_FIELDS = ("total_timesteps", "checkpoint_freq", "keep_checkpoints", "torch_threads", "progress_bar",
                    "verbose", "resume", "eval_freq", "eval_episodes", "curve_freq")


def parse_args(argv: list[str] | None = None) -> tuple[Args, set[str]]:
    """``(args, names given on the command line)``; a bad argument raises
    :class:`~impedance_envs._cli.UsageError`."""
    return parse(Args, argv, description=__doc__), given_fields(Args, argv)


def env_slug(env_id: str) -> str:
    return env_id.split("/")[-1].replace(":", "_")


def algo_class(name: str):
    """The algorithm class of ``--algo name`` (one of :data:`ALGOS`)."""
    from stable_baselines3 import PPO, SAC, TD3

    if name == "ars":
        from train.ars import ARS

        return ARS
    if name == "cmaes":
        from train.cmaes import CMAES

        return CMAES
    if name == "recurrentppo":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    return {"ppo": PPO, "sac": SAC, "td3": TD3}[name]


# --- the run directory -------------------------------------------------------------------------------


#: Integer hyperparameters and their least value (SB3 checks some of them deep inside, by assertion).
INT_HYPERPARAMS = {"n_timesteps": 1, "n_envs": 1, "n_steps": 1, "batch_size": 1, "n_epochs": 1,
                   "buffer_size": 1, "learning_starts": 0, "policy_delay": 1, "n_delta": 1, "n_top": 1,
                   "n_eval_episodes": 1}
#: Float hyperparameters that are fractions in [0, 1].
FRACTION_HYPERPARAMS = ("gamma", "gae_lambda", "tau")
#: Integer arguments and their least value.
INT_ARGS = {"total_timesteps": 1, "n_envs": 1, "checkpoint_freq": 1, "keep_checkpoints": 1, "eval_freq": 0,
            "eval_episodes": 1, "torch_threads": 1, "curve_freq": 0, "curve_objects": 1}


def check_args(args: Args) -> None:
    """Command-line values a run cannot start with: a :class:`UsageError` naming the argument."""
    import gymnasium as gym

    for name, low in INT_ARGS.items():
        v = getattr(args, name)
        if v is not None and v < low:
            raise UsageError(f"--{name.replace('_', '-')} must be >= {low}, got {v}")
    with blame(f"--env {args.env}", gym.error.Error):
        gym.spec(args.env)
    if args.vectorization == "batched" and not has_batched_adapter(args.env):
        raise UsageError(f"--vectorization batched: {args.env} has no batched VectorEnv with an SB3 adapter; "
                         "use auto, dummy or subproc")


def check_hyperparams(algo: str, hp: dict[str, Any], where: dict[str, str]) -> None:
    """Keys the algorithm does not take and out-of-range values, named by where they came from (``where``:
    key -> ``--hp key=value``; others are the YAML file's)."""
    import inspect

    cls = algo_class(algo)
    # seed, verbose, device and tensorboard_log are set by the run itself
    allowed = (set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env", "_init_setup_model",
                                                                   "seed", "verbose", "device", "tensorboard_log"}
               ) | set(META_KEYS)
    for key, value in hp.items():
        origin = where.get(key) or f"--hyperparams {where['__file__']}: {key}"
        if key not in allowed:
            raise UsageError(f"{origin}: {cls.__name__} has no hyperparameter {key!r} (it takes "
                             f"{', '.join(sorted(allowed))})")
        if key in INT_HYPERPARAMS and key not in ("n_timesteps",) and not (
                isinstance(value, int) and not isinstance(value, bool) and value >= INT_HYPERPARAMS[key]):
            raise UsageError(f"{origin}: must be an integer >= {INT_HYPERPARAMS[key]}, got {value!r}")
        if key == "n_timesteps" and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                                         and value >= 1):
            raise UsageError(f"{origin}: must be a number >= 1, got {value!r}")
        if key in FRACTION_HYPERPARAMS and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                                                and 0 <= value <= 1):
            raise UsageError(f"{origin}: must be a number in [0, 1], got {value!r}")
        with blame(origin, ValueError, TypeError):
            split_hyperparams({key: value})  # schedules ('lin_<float>'), policy_kwargs, train_freq


def resolve_config(args: Args) -> dict[str, Any]:
    """Args + merged hyperparameters (with ``--hp`` overrides): everything a run needs, as saved.

    Bad arguments (unknown env id, a missing or broken YAML, an unknown or out-of-range hyperparameter) raise
    :class:`~impedance_envs._cli.UsageError` naming the argument, before anything is written."""
    check_args(args)
    path = args.hyperparams or HYPERPARAMS_DIR / f"{args.algo}.yml"
    if not Path(path).is_file():
        raise UsageError(f"--hyperparams {str(path)!r}: no such file")
    with blame(f"--hyperparams {path}", ValueError, yaml.YAMLError, AttributeError):
        hp = load_hyperparams(args.algo, args.env, args.hyperparams)
    where = {"__file__": str(path)}
    for item in args.hp or []:
        key, _, value = item.partition("=")
        if not _ or not key:
            raise UsageError(f"--hp expects key=value, got {item!r}")
        with blame(f"--hp {item}", yaml.YAMLError):
            hp[key] = yaml.safe_load(value)
        where[key] = f"--hp {item}"
    check_hyperparams(args.algo, hp, where)
    pinned = []
    if hp.get("wrappers"):
        from agents.wrappers import pin_tuned_offsets

        with blame(f"wrappers ({where.get('wrappers', '--hyperparams')})", ValueError):
            hp["wrappers"], pinned = pin_tuned_offsets(hp["wrappers"], args.env, hp.get("env_kwargs"))
    n_envs = args.n_envs or int(hp.get("n_envs", 1))
    total = args.total_timesteps or int(float(hp.get("n_timesteps", 100_000)))
    args = dataclasses.replace(args, n_envs=n_envs, total_timesteps=total)
    config = {"args": dataclasses.asdict(args), "hyperparams": hp}
    if pinned:
        config["pinned"] = pinned
    return config


def identity_of(config: dict[str, Any]) -> dict[str, Any]:
    """The part of a config a checkpoint must match (see :data:`IDENTITY_FIELDS`)."""
    a = config["args"]
    hp = {k: v for k, v in config["hyperparams"].items() if k not in ("n_timesteps", "n_envs")}
    return {"env_id": a["env"], "algo": a["algo"], **{k: a[k] for k in IDENTITY_FIELDS[2:]}, "hyperparams": hp}


def package_versions() -> dict[str, Any]:
    from importlib import metadata

    from stable_baselines3.common.utils import get_system_info

    info, _ = get_system_info(print_info=False)
    pkgs = {}
    for name in ("impedance_envs", "stable-baselines3", "gymnasium", "torch", "numpy", "numba", "scipy", "mujoco"):
        try:
            pkgs[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pkgs[name] = None
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).parent, timeout=10).stdout.strip() or None
        # uncommitted changes to the library at training time (the envs' code is what a result depends on)
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "impedance_envs"], capture_output=True,
                               text=True, cwd=Path(__file__).parent, timeout=10).stdout.splitlines()
    except (OSError, subprocess.SubprocessError):
        commit, dirty = None, []
    return {"sb3_system_info": {k: str(v) for k, v in info.items()}, "packages": pkgs, "git_commit": commit,
            "git_uncommitted_library_files": [line[3:] for line in dirty]}


def write_run_files(run_dir: Path, config: dict[str, Any], argv: list[str] | None) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    ckpt.atomic_write_text(run_dir / "config.yaml", yaml.safe_dump(config, sort_keys=False))
    command = "python -m train.train " + shlex.join(sys.argv[1:] if argv is None else argv)
    with open(run_dir / "command.txt", "a") as f:
        f.write(f"# {time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}\n{command}\n")
    ckpt.atomic_write_text(run_dir / "versions.yaml", yaml.safe_dump(package_versions(), sort_keys=False))


# --- envs and model ----------------------------------------------------------------------------------


def build_env(config: dict[str, Any], seed_offset: int = 0):
    """The raw (unnormalized) training VecEnv of a config."""
    a, hp = config["args"], config["hyperparams"]
    return make_vec_env(a["env"], a["n_envs"], a["seed"] + seed_offset, hp.get("env_kwargs"), hp.get("wrappers"),
                        a["vectorization"])


def wrap_normalize(venv, hp: dict[str, Any], training: bool = True):
    from stable_baselines3.common.vec_env import VecNormalize

    norm = hp.get("normalize", False)
    if not norm:
        return venv
    kwargs = dict(norm) if isinstance(norm, dict) else {}
    kwargs.setdefault("gamma", hp.get("gamma", 0.99))
    return VecNormalize(venv, training=training, **kwargs)


def build_model(config: dict[str, Any], run_dir: Path):
    a, hp = config["args"], config["hyperparams"]
    kwargs, meta = split_hyperparams(hp)
    env = wrap_normalize(build_env(config), hp)
    if "action_noise" in meta:
        kwargs["action_noise"] = make_action_noise(meta["action_noise"], env.action_space.shape[0])
    model = algo_class(a["algo"])(meta["policy"], env, seed=a["seed"], tensorboard_log=str(run_dir / "tb"),
                                  verbose=a["verbose"], device="cpu", **kwargs)
    if meta.get("init_action") is not None and meta.get("init_parameters") is not None:
        raise ValueError("init_action and init_parameters both set a start; give one (init_action: null to start at "
                         "init_parameters)")
    if meta.get("init_action") is not None:
        from train.init_action import resolve_init_action, set_initial_action

        set_initial_action(model, resolve_init_action(meta["init_action"], a["env"], hp.get("env_kwargs"),
                                                      env.action_space.shape))
    if meta.get("init_parameters") is not None:
        from train.init_action import set_initial_parameters

        set_initial_parameters(model, meta["init_parameters"])
    return model


#: What SB3 and the envs raise while building on a value they refuse (SB3 checks some arguments by assertion).
BUILD_ERRORS = (ValueError, TypeError, AssertionError)


def _build_error(config: dict[str, Any], run_dir: Path) -> BaseException | None:
    """The :data:`BUILD_ERRORS` exception :func:`build_model` raises for ``config``, or None if it builds."""
    try:
        model = build_model(config, run_dir)
    except BUILD_ERRORS as exc:
        return exc
    model.get_env().close()
    return None


def _hyperparameter_culprit(config: dict[str, Any], run_dir: Path) -> str | None:
    """The arguments whose hyperparameter values make :func:`build_model` fail, found by building without them:
    the ``--hp`` item whose value alone breaks a build from the YAML file's values (or all ``--hp`` items if only
    their combination does), else the file itself if a build from SB3's defaults succeeds; None if even that
    fails (then the values are not the cause)."""
    a = config["args"]
    path = a["hyperparams"] or HYPERPARAMS_DIR / f"{a['algo']}.yml"
    from_file = load_hyperparams(a["algo"], a["env"], a["hyperparams"])
    overrides = []
    for item in a["hp"] or []:
        key, _, value = item.partition("=")
        overrides.append((item, key, yaml.safe_load(value)))

    def fails(hp: dict[str, Any]) -> bool:
        return _build_error({**config, "hyperparams": hp}, run_dir) is not None

    if overrides and not fails(from_file):
        for item, key, value in overrides:
            if fails({**from_file, key: value}):
                return f"--hp {item}"
        return "--hp " + " ".join(a["hp"])
    if not fails({k: from_file[k] for k in ("policy",) if k in from_file}):
        return f"--hyperparams {path}" + (" and --hp " + " ".join(a["hp"]) if overrides else "")
    return None


def _unsupported_action_space(config: dict[str, Any]) -> str | None:
    """``--algo``'s refusal of the env's action space (SAC and TD3 need a Box), as a message; else None."""
    import gymnasium as gym

    a = config["args"]
    if a["algo"] in ("ppo", "recurrentppo", "ars", "cmaes"):  # they act in Box and Discrete spaces
        return None
    env = gym.make(a["env"])
    space = env.action_space
    env.close()
    if isinstance(space, gym.spaces.Box):
        return None
    return f"--algo {a['algo']}: needs a continuous (Box) action space; {a['env']} has {space}"


def build_model_or_blame(config: dict[str, Any], run_dir: Path):
    """:func:`build_model`; a :data:`BUILD_ERRORS` exception is a :class:`UsageError` naming ``--algo`` when it
    cannot act in the env's action space, or the hyperparameter arguments when their values cause it
    (:func:`_hyperparameter_culprit`); otherwise it propagates: a bug keeps its traceback."""
    try:
        return build_model(config, run_dir)
    except BUILD_ERRORS as exc:
        refusal = _unsupported_action_space(config)
        if refusal is not None:
            raise UsageError(refusal) from exc
        culprit = _hyperparameter_culprit(config, run_dir)
        if culprit is None:
            raise
        raise UsageError(f"{culprit}: {exc or type(exc).__name__}") from exc


# --- the callback: checkpoints at rollout boundaries, best model on held-out seeds ---------------------


def save_model_with_stats(model, path: Path) -> None:
    """``path`` (zip) and ``<stem>_vecnormalize.pkl`` beside it, each replaced atomically."""
    tmp = path.with_name(path.stem + ".tmp.zip")
    model.save(tmp)
    os.replace(tmp, path)
    vecnorm = model.get_vec_normalize_env()
    if vecnorm is not None:
        stats = path.with_name(path.stem + "_vecnormalize.pkl")
        with open(stats.with_suffix(".tmp"), "wb") as f:
            pickle.dump(vecnorm, f)
        os.replace(stats.with_suffix(".tmp"), stats)


def _sync_normalization(train_env, eval_env) -> None:
    """The eval env's VecNormalize statistics set to the training env's (as SB3's ``sync_envs_normalization``,
    which needs both wrapper chains to have the same depth; the batched training env has VecMonitor and the vec
    wrappers under its VecNormalize, the eval env a DummyVecEnv of wrapped single envs)."""
    from stable_baselines3.common.vec_env import unwrap_vec_normalize

    src, dst = unwrap_vec_normalize(train_env), unwrap_vec_normalize(eval_env)
    if src is not None and dst is not None:
        dst.obs_rms = copy.deepcopy(src.obs_rms)
        dst.ret_rms = copy.deepcopy(src.ret_rms)


def _make_callback(config: dict[str, Any], run_dir: Path, state: dict[str, Any]):
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.evaluation import evaluate_policy

    a, hp = config["args"], config["hyperparams"]
    identity = identity_of(config)

    class RunCallback(BaseCallback):
        """Checkpoint every ``checkpoint_freq`` steps at a rollout boundary; keep ``best.zip`` by eval reward.

        Its counters live in ``state`` and are saved inside each checkpoint, so the schedule of checkpoints
        and evaluations does not restart after a resume.
        """

        def _init_callback(self) -> None:
            self.eval_env = None
            if a["eval_freq"] > 0:
                raw = make_vec_env(a["env"], 1, a["eval_seed"], hp.get("env_kwargs"), hp.get("wrappers"), "dummy")
                self.eval_env = wrap_normalize(raw, hp, training=False)
                if self.eval_env is not raw:
                    self.eval_env.norm_reward = False
            self.scorer, self.t0 = None, time.time()
            if a.get("curve_freq", 0) > 0:
                from train.curve import HeldoutScorer

                self.scorer = HeldoutScorer(a["env"], hp.get("env_kwargs"), hp.get("wrappers"),
                                            a.get("curve_objects", 20), a.get("curve_seed", 2_000_000))
                state.setdefault("next_curve", 0)
            state.setdefault("last_checkpoint", self.model.num_timesteps)
            state.setdefault("next_eval", a["eval_freq"])
            state.setdefault("best_mean_reward", -float("inf"))

        def _checkpoint(self) -> None:
            ckpt.save_checkpoint(run_dir / "checkpoints", self.model, identity, dict(state),
                                 keep=a["keep_checkpoints"])

        def _curve_point(self) -> None:
            from train.curve import CURVE_COLUMNS, train_return

            scores = self.scorer.score(self.model)
            row = {"step": self.model.num_timesteps, "wall_s": round(time.time() - self.t0, 2),
                   "train_return": train_return(self.model), **scores}
            path = run_dir / "curve.csv"
            new = not path.exists()
            with open(path, "a") as f:
                if new:
                    f.write(",".join(CURVE_COLUMNS) + "\n")
                f.write(",".join(str(row[c]) for c in CURVE_COLUMNS) + "\n")
            self.logger.record("curve/composite", scores["composite"])
            if scores["composite"] < state.get("best_curve_composite", float("inf")):
                # model selection on the curve's objects (held out from training, never the final evaluation's)
                state["best_curve_composite"] = scores["composite"]
                save_model_with_stats(self.model, run_dir / "best_curve.zip")

        def _on_rollout_start(self) -> None:
            if self.scorer is not None and self.model.num_timesteps >= state["next_curve"]:
                state["next_curve"] = self.model.num_timesteps + a["curve_freq"]
                self._curve_point()
            if self.model.num_timesteps - state["last_checkpoint"] >= a["checkpoint_freq"]:
                state["last_checkpoint"] = self.model.num_timesteps
                self._checkpoint()

        def _on_step(self) -> bool:
            if self.eval_env is not None and self.model.num_timesteps >= state["next_eval"]:
                state["next_eval"] += a["eval_freq"]
                _sync_normalization(self.training_env, self.eval_env)
                mean, std = evaluate_policy(self.model, self.eval_env, n_eval_episodes=a["eval_episodes"],
                                            deterministic=True, warn=False)
                self.logger.record("eval/mean_reward", mean)
                if mean > state["best_mean_reward"]:
                    state["best_mean_reward"] = float(mean)
                    save_model_with_stats(self.model, run_dir / "best.zip")
            return True

        def _on_training_end(self) -> None:
            if self.scorer is not None:
                self._curve_point()
                self.scorer.close()
            state["last_checkpoint"] = self.model.num_timesteps
            self._checkpoint()

    return RunCallback()


# --- main --------------------------------------------------------------------------------------------


def train(args: Args, given: set[str] | None = None, argv: list[str] | None = None):
    """Train (or resume) and return the model. ``given``: names set on the command line (for resume)."""
    import torch

    torch.set_num_threads(args.torch_threads)
    given = given if given is not None else set()

    if args.resume:
        run_dir = Path(args.resume)
        if not (run_dir / "config.yaml").exists():
            raise UsageError(f"--resume {run_dir}: no config.yaml there")
        config = yaml.safe_load((run_dir / "config.yaml").read_text())
        saved = config["args"]
        clash = [f"{k}: run={saved.get(k)!r} command line={getattr(args, k)!r}" for k in sorted(given)
                 if k not in RESUMABLE_FIELDS and getattr(args, k) != saved.get(k)]
        if clash:
            raise UsageError(f"--resume {run_dir}: the command line contradicts the run's config: {'; '.join(clash)}")
        for k in given & set(RESUMABLE_FIELDS):
            saved[k] = getattr(args, k)
        saved["resume"] = str(run_dir)
        identity = identity_of(config)
        path = ckpt.latest_checkpoint(run_dir / "checkpoints")
        step = ckpt.verify_checkpoint(path, identity)["step"]
        model, state, exact = ckpt.load_checkpoint(
            path, identity, algo_class(config["args"]["algo"]), lambda: build_env(config, seed_offset=step))
        if not exact:
            print(f"resume: env state not restored (not picklable, or from another version); envs re-seeded with "
                  f"seed + {step} (not bit-exact)")
        write_run_files(run_dir, config, argv)
        print(f"resumed {run_dir} from {path.name} (step {model.num_timesteps})")
    else:
        config = resolve_config(args)
        run_dir = Path(args.run_dir or f"runs/{env_slug(args.env)}_{args.algo}_s{args.seed}")
        if (run_dir / "checkpoints" / ckpt.LATEST).exists():
            raise UsageError(f"--run-dir {run_dir} already holds a run: --resume {run_dir}, or choose another "
                             "--run-dir")
        # the model (and its envs) first: hyperparameters or env_kwargs SB3 or the env refuse leave no run dir
        model, state = build_model_or_blame(config, run_dir), {}
        output_dir(run_dir, "--run-dir")
        write_run_files(run_dir, config, argv)

    a = config["args"]
    remaining = a["total_timesteps"] - model.num_timesteps
    t0 = time.time()
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=_make_callback(config, run_dir, state),
                    reset_num_timesteps=not args.resume, tb_log_name="run", progress_bar=a["progress_bar"])
    save_model_with_stats(model, run_dir / "final.zip")
    if not (run_dir / "best.zip").exists():
        save_model_with_stats(model, run_dir / "best.zip")
    with open(run_dir / "timing.txt", "a") as f:
        f.write(f"{model.num_timesteps} steps, {time.time() - t0:.1f} s wall this session\n")
    return model


def main(argv: list[str] | None = None) -> None:
    def body(args: Args) -> None:
        try:
            train(args, given_fields(Args, argv), argv)
        except ckpt.CheckpointError as exc:
            raise UsageError(f"--resume {args.resume}: refusing to resume: {exc}") from None

    run_cli(Args, body, argv, description=__doc__)


if __name__ == "__main__":
    main()
