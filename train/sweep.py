"""Seeds and hyperparameter sweeps over :func:`train.train.train`, on Optuna with a database storage.

    pip install -e ".[sweep]"          # optuna; the local default (train.train) needs none of this
    python -m train.sweep --env Pendulum-v1 --algo ppo --n-trials 20 --total-timesteps 20000 \\
        --storage sqlite:///runs/sweeps/pendulum.db --study pendulum-ppo
    python -m train.sweep --env impedance_envs/GripperGrasp-v0 --algo ppo --seeds 0 1 2 3 \\
        --storage sqlite:///runs/sweeps/grasp.db --study grasp-seeds

As in rl-baselines3-zoo, every worker started with the same ``--storage`` and ``--study`` (on this machine
or others sharing a database such as ``postgresql://...``) pulls the next trial from the study, so the same
command run N times, each with its own ``--sampler-seed``, runs N trials in parallel (with one seed the workers'
TPE samplers draw the same parameters: measured, two workers' first trials were identical). A trial is an
ordinary run under ``<sweep-dir>/trial_<n>`` (config, checkpoints, TensorBoard) scored by the mean reward of its
final model (``--score composite``: minus its mean composite score), normalization frozen, on ``--eval-episodes``
held-out episodes. ``--seeds`` turns the sweep into a grid over seeds with the YAML's hyperparameters; otherwise
the space of ``train/hyperparams/search.yml`` for the algorithm is searched (TPE).
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml

from impedance_envs._cli import REMAINDER, UsageError, at_least, blame, output_dir, run_cli
from train.envs import make_vec_env
from train.train import ALGOS, parse_args, resolve_config, train

SEARCH_SPACE = Path(__file__).parent / "hyperparams" / "search.yml"


def suggest(trial, space: dict[str, Any]) -> list[str]:
    """``--hp key=value`` overrides drawn from ``space`` (``{key: {low, high, log} | {choices: [...]}}``)."""
    overrides = []
    for key, dist in space.items():
        if "choices" in dist:
            idx = trial.suggest_categorical(key, list(range(len(dist["choices"]))))
            value = dist["choices"][idx]
        elif isinstance(dist["low"], int) and isinstance(dist["high"], int) and not dist.get("log"):
            value = trial.suggest_int(key, dist["low"], dist["high"])
        else:
            value = trial.suggest_float(key, float(dist["low"]), float(dist["high"]), log=bool(dist.get("log")))
        overrides.append(f"{key}={yaml.safe_dump(value, default_flow_style=True).strip().removesuffix('...').strip()}")
    return overrides


def score(run_dir: Path, n_episodes: int, seed: int) -> float:
    """Mean reward of ``final.zip`` on held-out seeds, its VecNormalize statistics frozen."""
    from stable_baselines3.common.evaluation import evaluate_policy

    from train.train import algo_class

    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    a, hp = config["args"], config["hyperparams"]
    env = make_vec_env(a["env"], 1, seed, hp.get("env_kwargs"), hp.get("wrappers"), "dummy")
    stats = run_dir / "final_vecnormalize.pkl"
    if stats.exists():
        vecnorm = pickle.loads(stats.read_bytes())
        vecnorm.set_venv(env)
        vecnorm.training, vecnorm.norm_reward = False, False
        env = vecnorm
    model = algo_class(a["algo"]).load(run_dir / "final.zip", device="cpu")
    mean, _ = evaluate_policy(model, env, n_eval_episodes=n_episodes, deterministic=True, warn=False)
    return float(mean)


def score_composite(run_dir: Path, n_objects: int, seed: int) -> float:
    """Minus the mean composite score (the env record's; lower is better, so the study still maximizes) of
    ``final.zip`` on ``n_objects`` held-out objects (reset seeds ``seed`` ..), its VecNormalize statistics
    frozen: the number the reports rank policies by (:class:`train.curve.HeldoutScorer`)."""
    from train.curve import HeldoutScorer
    from train.train import algo_class

    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    a, hp = config["args"], config["hyperparams"]
    model = algo_class(a["algo"]).load(run_dir / "final.zip", device="cpu")
    stats = run_dir / "final_vecnormalize.pkl"
    vecnorm = pickle.loads(stats.read_bytes()) if stats.exists() else None
    scorer = HeldoutScorer(a["env"], hp.get("env_kwargs"), hp.get("wrappers"), n_objects, seed)
    try:
        return -scorer.score(model, vecnorm)["composite"]
    finally:
        scorer.close()


@dataclass
class Args:
    """Seeds and hyperparameter sweeps over train.train, on Optuna with a database storage."""

    env: str
    """registered Gymnasium id"""
    algo: Literal[ALGOS] = "ppo"
    """the algorithm (train.train's --algo; its search space: the YAML's entry of that name)"""
    total_timesteps: Annotated[int | None, at_least(1)] = None
    """env steps per trial (None: the YAML's)"""
    n_trials: Annotated[int, at_least(1)] = 10
    """trials this worker runs"""
    seeds: list[int] | None = None
    """grid over these seeds with the YAML's hyperparameters, no search"""
    storage: str | None = None
    """optuna storage URL, e.g. sqlite:///runs/sweeps/x.db"""
    study: str | None = None
    """study name (None: <env>-<algo>)"""
    sweep_dir: str | None = None
    """trial runs go here (None: runs/sweeps/<study>)"""
    eval_episodes: Annotated[int, at_least(1)] = 10
    """held-out episodes that score a trial's final model"""
    eval_seed: int = 3_000_000
    """first reset seed of the scoring episodes"""
    score: Literal["reward", "composite"] = "reward"
    """trial value: mean reward on --eval-episodes episodes, or minus the mean composite score on --eval-episodes
    held-out objects"""
    space: str | None = None
    """search-space YAML (None: search.yml beside the hyperparameter files)"""
    sampler_seed: int = 0
    """seed of this worker's TPE sampler: give each worker of one study its own (0, 1, ...); workers with one
    seed draw the same trials"""
    train_args: Annotated[list[str], REMAINDER] = field(default_factory=list)
    """the rest of the command line, passed on to train.train (e.g. --train-args --hp n_steps=256)"""


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, sweep, argv, description=__doc__)


def _open_study(optuna, args, study_name: str, sampler):
    """The Optuna study; a bad ``--storage`` is a usage error. A SQLite file's directory is created."""
    errors: tuple = (ValueError, ImportError)
    try:
        import sqlalchemy.exc

        errors += (sqlalchemy.exc.SQLAlchemyError,)
    except ImportError:
        pass
    if args.storage and args.storage.startswith("sqlite:///"):
        output_dir(Path(args.storage[len("sqlite:///"):]).parent, "--storage")
    with blame(f"--storage {args.storage}", *errors):
        return optuna.create_study(study_name=study_name, storage=args.storage, sampler=sampler,
                                   direction="maximize", load_if_exists=True)


def sweep(args: Args) -> None:
    try:
        import optuna
    except ImportError as exc:
        raise UsageError('train.sweep needs optuna: pip install -e ".[sweep]"') from exc

    if args.seeds is not None and not args.seeds:
        raise UsageError("--seeds: give at least one seed (or leave --seeds out to search hyperparameters)")
    # the trial command line without the sampled values: bad --env/--algo/--train-args fail here, not in a trial
    base = ["--env", args.env, "--algo", args.algo, "--no-progress-bar", *args.train_args]
    try:
        base_args = parse_args(base)[0]
    except UsageError as exc:
        raise UsageError(f"--train-args: {exc}") from None
    resolve_config(base_args)
    study_name = args.study or f"{args.env.split('/')[-1]}-{args.algo}"
    sweep_dir = Path(args.sweep_dir or f"runs/sweeps/{study_name}")
    space_path = Path(args.space) if args.space else SEARCH_SPACE
    if not space_path.is_file():
        raise UsageError(f"--space {space_path}: no such file")
    space = (yaml.safe_load(space_path.read_text()) or {}).get(args.algo, {})
    if args.seeds:
        sampler = optuna.samplers.GridSampler({"seed": list(args.seeds)})
        n_trials = min(args.n_trials, len(args.seeds)) if args.n_trials else len(args.seeds)
    else:
        sampler = optuna.samplers.TPESampler(seed=args.sampler_seed)
        n_trials = args.n_trials
    study = _open_study(optuna, args, study_name, sampler)
    output_dir(sweep_dir, "--sweep-dir")

    def objective(trial) -> float:
        run_dir = sweep_dir / f"trial_{trial.number:04d}"
        argv_t = ["--env", args.env, "--algo", args.algo, "--run-dir", str(run_dir), "--no-progress-bar",
                  *args.train_args]
        if args.total_timesteps:
            argv_t += ["--total-timesteps", str(args.total_timesteps)]
        if args.seeds:
            argv_t += ["--seed", str(trial.suggest_categorical("seed", list(args.seeds)))]
        else:
            argv_t += ["--hp", *suggest(trial, space)]
        trial.set_user_attr("run_dir", str(run_dir))
        trial.set_user_attr("config", resolve_config(parse_args(argv_t)[0]))
        train(*parse_args(argv_t), argv=argv_t)
        if args.score == "composite":
            return score_composite(run_dir, args.eval_episodes, args.eval_seed)
        return score(run_dir, args.eval_episodes, args.eval_seed)

    study.optimize(objective, n_trials=n_trials)
    best = study.best_trial
    print(f"best trial {best.number}: {best.value:.4g} {best.params} -> {best.user_attrs.get('run_dir')}")


if __name__ == "__main__":
    main()
