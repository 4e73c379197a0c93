"""Learning curves of training runs: training return and held-out composite score against environment steps.

    python -m agents.learning_curve runs/contact_s0 runs/contact_s1 --seed 7000000 --n-objects 20 \\
        --out agents/zoo/RccContact-v0/learning_curve.png

For every run: the training return is TensorBoard's ``rollout/ep_rew_mean`` (SB3's mean over the last 100
finished training episodes, raw env rewards); the held-out composite score (``eval.compare.COMPOSITE``, lower is
better) is measured here for every checkpoint the run kept (``--keep-checkpoints``), the policy deterministic and
its VecNormalize statistics frozen, on the objects of reset seeds ``--seed`` .. ``--seed + --n-objects - 1``
(keep them apart from the final evaluation's seeds). Baselines given with ``--baselines`` are drawn as
horizontal lines measured on the same objects. Writes the plot and ``<out stem>.json`` with every number.
"""

from __future__ import annotations

import json
import pickle
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import numpy as np
import tyro
import yaml

from impedance_envs._cli import UsageError, at_least, output_dir, run_cli


def training_return(run: Path) -> tuple[list[int], list[float]]:
    """(steps, ep_rew_mean) from the run's TensorBoard events."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    steps: dict[int, float] = {}
    for events in sorted((run / "tb").rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(events), size_guidance={"scalars": 0})
        acc.Reload()
        if "rollout/ep_rew_mean" in acc.Tags().get("scalars", []):
            for e in acc.Scalars("rollout/ep_rew_mean"):
                steps[int(e.step)] = float(e.value)
    keys = sorted(steps)
    return keys, [steps[k] for k in keys]


def checkpoint_agents(run: Path):
    """(step, Agent) for every checkpoint kept in ``run/checkpoints``, oldest first."""
    from agents.policies import Agent
    from train.train import algo_class

    config = yaml.safe_load((run / "config.yaml").read_text())
    a, hp = config["args"], config["hyperparams"]
    out = []
    for d in sorted((run / "checkpoints").glob("step_*")):
        if not (d / "model.zip").exists() or d.name.endswith(".tmp"):
            continue
        model = algo_class(a["algo"]).load(d / "model.zip", device="cpu")
        vecnorm = None
        if (d / "vecnormalize.pkl").exists():
            vecnorm = pickle.loads((d / "vecnormalize.pkl").read_bytes())
        out.append((int(d.name.split("_")[1]), Agent(model, vecnorm, a["env"], hp.get("env_kwargs"),
                                                     hp.get("wrappers"))))
    return a["env"], out


def composite_of(policy, env, env_id: str, seeds: list[int]) -> float:
    """Mean composite score of ``policy`` acting in ``env`` on the objects of reset ``seeds``."""
    from eval.compare import composite_score, run_episode

    return float(np.mean([composite_score(env_id, run_episode(env, policy, s, None)[0]) for s in seeds]))


def curves(runs: list[Path], seed: int, n_objects: int, baselines: list[str]) -> dict:
    from eval.compare import load_policy

    seeds = list(range(seed, seed + n_objects))
    result = {"seeds": [seed, seed + n_objects - 1], "runs": {}, "baselines": {}}
    env_id = None
    for run in runs:
        env_id, agents = checkpoint_agents(run)
        steps, ret = training_return(run)
        held = []
        for step, agent in agents:
            env = agent.make_env()
            held.append([step, composite_of(agent, env, env_id, seeds)])
            env.close()
            print(f"{run}: step {step}: held-out composite {held[-1][1]:.4f}", flush=True)
        result["runs"][str(run)] = {"train_steps": steps, "train_return": ret, "heldout": held}
    for name in baselines:
        spec = load_policy(name, env_id, {})
        env = spec.make_env(env_id)
        result["baselines"][name] = composite_of(spec.build(env), env, env_id, seeds)
        env.close()
    result["env"] = env_id
    return result


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.6))
    for i, (run, r) in enumerate(result["runs"].items()):
        label = Path(run).name
        ax1.plot(np.asarray(r["train_steps"]) / 1e6, r["train_return"], color=f"C{i}", lw=1, label=label)
        if r["heldout"]:
            s, c = zip(*r["heldout"], strict=True)
            ax2.plot(np.asarray(s) / 1e6, c, "o-", color=f"C{i}", lw=1, ms=3, label=label)
    for j, (name, v) in enumerate(result["baselines"].items()):
        ax2.axhline(v, color=f"C{j + len(result['runs'])}", ls="--", lw=1, label=name)
    ax1.set_xlabel("env steps [millions]")
    ax1.set_ylabel("training return (ep_rew_mean)")
    ax2.set_xlabel("env steps [millions]")
    ax2.set_ylabel("held-out composite (lower is better)")
    ax2.set_title(f"reset seeds {result['seeds'][0]}..{result['seeds'][1]}", fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(result["env"], fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@dataclass
class Args:
    """Learning curves of training runs: training return and held-out composite score against environment steps."""

    runs: Annotated[list[str], tyro.conf.Positional]
    """run directories of train.train (their checkpoints are evaluated)"""
    out: str
    """output PNG (the numbers go to <stem>.json beside it)"""
    seed: Annotated[int, at_least(0)] = 7_000_000
    """first held-out reset seed"""
    n_objects: Annotated[int, at_least(1)] = 20
    """held-out objects per checkpoint"""
    baselines: list[str] = field(default_factory=lambda: ["analog", "tuned"])
    """baselines drawn as lines"""


def run(a: Args) -> None:
    runs = [Path(r) for r in a.runs]
    for r in runs:
        if not (r / "config.yaml").is_file() or not (r / "checkpoints").is_dir():
            raise UsageError(f"runs: {r} is not a run directory of train.train (no config.yaml / checkpoints)")
    out = Path(a.out)
    output_dir(out.parent, "--out")
    result = curves(runs, a.seed, a.n_objects, a.baselines)
    out.with_suffix(".json").write_text(json.dumps(result, indent=1) + "\n")
    plot(result, out)
    print(f"wrote {out} and {out.with_suffix('.json')}")


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, run, argv, description=__doc__)


if __name__ == "__main__":
    main()
