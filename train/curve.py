"""Learning curves: the composite score of the current policy on a small fixed set of held-out objects.

``train.train --curve-freq N`` scores the policy (:class:`HeldoutScorer`) at the first rollout boundary after
every ``N`` env steps (and before the first rollout: the initial policy) and appends a row to ``<run>/curve.csv``:
env steps, wall seconds since the run (session) started, the mean training return of the last 100 episodes
(SB3's ``ep_info_buffer``: shaped reward, VecNormalize-free), and on the ``--curve-objects`` objects (reset
seeds ``--curve-seed`` ..) the mean composite score (:func:`eval.compare.composite_score`, the env record's),
success rate and first-impact error (NaN where the env has none) of the deterministic policy through the
run's current normalization statistics (read, never updated). The objects are the same at every evaluation, so
the curve is paired along training. One episode per object, all objects in one batched env where the env has one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated

import numpy as np
import tyro

from impedance_envs._cli import UsageError, run_cli

CURVE_COLUMNS = ("step", "wall_s", "train_return", "composite", "success", "first_impact_error")


class HeldoutScorer:
    """Scores a model's deterministic policy on ``n_objects`` fixed objects (reset seeds ``seed`` ..)."""

    def __init__(self, env_id: str, env_kwargs: dict | None, wrappers: list | None, n_objects: int, seed: int):
        from eval.compare import COMPOSITE
        from train.envs import has_batched_adapter, make_vec_env

        if env_id not in COMPOSITE:
            raise ValueError(f"--curve-freq: {env_id} has no composite score (impedance_envs.registry)")
        self.env_id, self.n, self.seed = env_id, int(n_objects), int(seed)
        vec = "batched" if has_batched_adapter(env_id) else "dummy"
        self.venv = make_vec_env(env_id, self.n, self.seed, env_kwargs, wrappers, vec)

    def score(self, model, norm=None) -> dict[str, float]:
        """Mean composite, success and first-impact error; observations normalized by ``norm`` (a VecNormalize,
        read only) or else the model's own."""
        from eval.compare import composite_score

        norm = norm if norm is not None else model.get_vec_normalize_env()
        self.venv.seed(self.seed)
        obs = self.venv.reset()
        metrics: list[dict | None] = [None] * self.n
        while any(m is None for m in metrics):
            x = norm.normalize_obs(obs) if norm is not None else obs
            action, _ = model.predict(x, deterministic=True)
            obs, _, dones, infos = self.venv.step(action)
            for i in np.flatnonzero(dones):
                if metrics[i] is None:
                    metrics[i] = dict(infos[i]["metrics"])
        for m in metrics:
            m["composite"] = composite_score(self.env_id, m)
        def mean(key):  # NaN for a metric the env does not report (first impact: the grasp only)
            return float(np.mean([float(m.get(key, math.nan)) for m in metrics]))
        return {"composite": mean("composite"), "success": mean("success"),
                "first_impact_error": mean("first_impact_error")}

    def close(self) -> None:
        self.venv.close()


def train_return(model) -> float:
    """Mean return of the episodes in the model's episode buffer, NaN before the first: SB3's last (up to 100)
    finished training episodes for PPO/SAC/TD3, every episode of the last generation's candidates for ARS and CMA-ES
    (train.ars resets the buffer each generation)."""
    buf = getattr(model, "ep_info_buffer", None) or []
    return float(np.mean([e["r"] for e in buf])) if len(buf) else math.nan


def read_curve(path) -> dict[str, np.ndarray]:
    """``curve.csv`` as columns."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: np.atleast_1d(data[name]) for name in data.dtype.names}


def plot_curves(runs: dict[str, str], path, title: str = "", reference: dict[str, float] | None = None) -> None:
    """Training return and held-out composite against env steps for ``{label: curve.csv}``; ``reference``:
    horizontal lines (e.g. analog / tuned / oracle composites on the same objects)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for i, (label, csv) in enumerate(runs.items()):
        c = read_curve(csv)
        ax1.plot(c["step"], c["train_return"], color=f"C{i}", lw=1, label=label)
        ax2.plot(c["step"], c["composite"], color=f"C{i}", lw=1, marker=".", label=label)
    for j, (name, value) in enumerate((reference or {}).items()):
        ax2.axhline(value, color="k", lw=0.8, ls=("--", ":", "-.", (0, (1, 4)))[j % 4], label=name)
    ax1.set_ylabel("training return\n(last 100 episodes)")
    ax2.set_ylabel("held-out composite\n(lower is better)")
    ax2.set_xlabel("env steps")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    ax2.legend(fontsize=7)
    ax1.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@dataclass
class Args:
    """Plot learning curves (curve.csv of train.train --curve-freq)."""

    runs: Annotated[list[str], tyro.conf.Positional]
    """label=path/to/curve.csv, one per run"""
    out: str
    """the PNG"""
    title: str = ""
    """the plot's title"""
    ref: list[str] = field(default_factory=list)
    """name=value horizontal reference lines (composite)"""


def _pairs(items: list[str], what: str) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise UsageError(f"{what}: expected name=value, got {item!r}")
        out[key] = value
    return out


def _plot(a: Args) -> None:
    refs = {}
    for k, v in _pairs(a.ref, "--ref").items():
        try:
            refs[k] = float(v)
        except ValueError:
            raise UsageError(f"--ref {k}={v}: the value must be a number") from None
    plot_curves(_pairs(a.runs, "runs"), a.out, a.title, refs)


def main(argv: list[str] | None = None) -> None:
    """``python -m train.curve --out curves.png [--ref name=value ...] label=run_dir/curve.csv ...``"""
    run_cli(Args, _plot, argv, description=__doc__)


if __name__ == "__main__":
    main()
