"""Probe: does a gain vector chosen from the observed target force beat the tuned constant?

    python -m agents.probes.target_force_schedule --env impedance_envs/GripperTransport-v0 \
        --objects 128 --generations 25 [--kind lin]

One constant action per episode, ``a = clip(W f + b)`` with ``f = (1, F_target / 20 N - 0.55)`` (``kind lin``;
``const``: ``f = 1``; ``contact``: two such actions, the first until the close-to-force supervisor has found the
object, the second after -- eval.tune's ``contact`` schedule, a two-phase schedule switched by the device's own
contact detection), searched by :func:`eval.tune.cma_search` (elitist CMA-ES from the tuned action, sigma
0.2, popsize 10) on the training objects of reset seeds 0 .. objects-1, each candidate scored by the env
record's composite over them (:func:`eval.tune.evaluate`, one batched rollout); then the best and the tuned
action are compared on 100 validation objects of reset seeds 8,000,000+ (paired mean difference and 1.98
standard errors). The episode's target force is what the agent observes before it touches anything, so this
bounds what a schedule in that observation alone can capture of the oracle's margin.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401
from eval.tune import cma_search, evaluate
from impedance_envs.baselines.tuned import tuned_values
from impedance_envs.gripper.layout import T


def target_forces(env_id: str, seeds) -> np.ndarray:
    spec = gym.spec(env_id)
    vec = gym.envs.registration.load_env_creator(spec.vector_entry_point)(
        num_envs=len(seeds), max_episode_steps=spec.max_episode_steps)
    vec.reset(seed=[int(s) for s in seeds])
    ft = vec.core.TASK[:, T.TARGET_FORCE].copy()
    vec.close()
    return ft


def features(ft: np.ndarray, kind: str) -> np.ndarray:
    one = np.ones((len(ft), 1))
    return one if kind == "const" else np.concatenate([one, (ft / 20.0 - 0.55)[:, None]], 1)


def rows(x, feats, seeds, kind: str = "lin"):
    x = np.asarray(x)
    if kind != "contact":
        acts = np.clip(feats @ x.reshape(feats.shape[1], -1), -1, 1)
        return [({"kind": "constant", "action": [float(v) for v in a]}, int(s))
                for a, s in zip(acts, seeds, strict=True)]
    half = len(x) // 2
    a1, a2 = (np.clip(feats @ xi.reshape(feats.shape[1], -1), -1, 1) for xi in (x[:half], x[half:]))
    return [({"kind": "contact", "action1": [float(v) for v in p], "action2": [float(v) for v in q]}, int(s))
            for p, q, s in zip(a1, a2, seeds, strict=True)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", required=True)
    ap.add_argument("--kind", choices=("const", "lin", "contact"), default="lin")
    ap.add_argument("--objects", type=int, default=128)
    ap.add_argument("--generations", type=int, default=25)
    ap.add_argument("--out", default=None, help="JSON with the searched parameters and the scores")
    a = ap.parse_args()
    tuned = np.asarray(tuned_values(a.env)["action"], dtype=float)
    train, val = np.arange(a.objects), np.arange(8_000_000, 8_000_100)
    f_tr, f_val = features(target_forces(a.env, train), a.kind), features(target_forces(a.env, val), a.kind)
    x0 = np.concatenate([tuned, np.zeros(len(tuned) * (f_tr.shape[1] - 1))])
    if a.kind == "contact":  # the same start for both phases: the tuned constant
        x0 = np.concatenate([x0, x0])

    def objective(xs):
        ms = evaluate(a.env, [r for x in xs for r in rows(x, f_tr, train, a.kind)])
        return list(np.array([m["composite"] for m in ms]).reshape(len(xs), len(train)).mean(1))

    t0 = time.time()
    best, best_f, evals = cma_search(objective, x0, 0.2, 10, a.generations, 0)
    tuned_f = objective([x0])[0]
    mv, mt = evaluate(a.env, rows(best, f_val, val, a.kind)), evaluate(a.env, rows(x0, f_val, val, a.kind))
    c, ct = np.array([m["composite"] for m in mv]), np.array([m["composite"] for m in mt])
    d = c - ct
    out = {"env": a.env, "kind": a.kind, "x": [float(v) for v in best], "train": best_f, "train_tuned": tuned_f,
           "evaluations": evals, "wall_s": round(time.time() - t0, 1), "validation": float(c.mean()),
           "validation_tuned": float(ct.mean()), "paired": float(d.mean()),
           "paired_1.98se": float(1.98 * d.std(ddof=1) / np.sqrt(len(d)))}
    print(json.dumps(out, indent=1))
    if a.out:
        with open(a.out, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
