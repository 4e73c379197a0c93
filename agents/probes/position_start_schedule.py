"""Probe: does a GripperPosition-v0 gain vector chosen from the targets *and the start positions* beat tuned?

    python -m agents.probes.position_start_schedule --kind ts --generations 20 \\
        --out agents/zoo/GripperPosition-v0/probes/start_schedule.json

One constant action per episode, ``a = clip(W f)`` with ``f = (1, targets, starts)`` (``kind ts``; ``t``: the
targets only), targets and starts observed at reset (over the 3.175 cm open position, centred on the middle of
the target range, as the zoo recipe's ``observation_subset`` offset). CMA-ES (``cma``, popsize 10, sigma 0.05,
from the tuned action) on the 128 training objects of reset seeds 0..127, each generation under new sensor
noise (the envs' ``noise_seed`` option), the kept candidate re-scored with every generation and replaced by the
generation's best (scores of different generations are of different noise); then the kept candidate and the
tuned action on 100 validation objects of reset seeds 8,100,000+ (their own noise; paired mean difference and
1.98 standard errors). A deployable policy would read the starts from its first observation.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401
from eval.tune import cma_seed, evaluate
from impedance_envs.baselines.tuned import tuned_values
from impedance_envs.gripper.layout import S, T
from impedance_envs.gripper.params import FULLY_OPEN

ENV = "impedance_envs/GripperPosition-v0"
#: the middle of the target range over the open position (left finger; the right one mirrored)
CENTRE = np.array([-0.5315, 0.5315])


def features(seeds, kind: str) -> np.ndarray:
    """(1, targets[, starts]) of each reset seed's episode, centred."""
    vec = gym.envs.registration.load_env_creator(gym.spec(ENV).vector_entry_point)(
        num_envs=len(seeds), max_episode_steps=gym.spec(ENV).max_episode_steps)
    vec.reset(seed=[int(s) for s in seeds])
    t = vec.core.TASK[:, [T.TARGET1, T.TARGET2]] / FULLY_OPEN - CENTRE
    x = vec.core.X[:, [S.X1, S.X2]] / FULLY_OPEN - CENTRE
    vec.close()
    return np.concatenate([np.ones((len(seeds), 1)), t] + ([x] if kind == "ts" else []), 1)


def actions(x, feats: np.ndarray, n_act: int) -> np.ndarray:
    return np.clip(feats @ np.asarray(x).reshape(feats.shape[1], n_act), -1, 1)


def composites(xs, feats, seeds, n_act: int, generation: int | None = None) -> np.ndarray:
    """(candidates, objects) composite scores; ``generation``: under that generation's noise seeds."""
    rows, opts = [], []
    for x in xs:
        for a, s in zip(actions(x, feats, n_act), seeds, strict=True):
            rows.append(({"kind": "constant", "action": [float(v) for v in a]}, int(s)))
            opts.append(None if generation is None else {"noise_seed": int(1_000_000 * (generation + 1) + s)})
    ms = evaluate(ENV, rows, options=opts)
    return np.array([m["composite"] for m in ms]).reshape(len(xs), len(seeds))


def main() -> None:
    import cma

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kind", choices=("t", "ts"), default="ts")
    ap.add_argument("--generations", type=int, default=20)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    train, val = np.arange(128), np.arange(8_100_000, 8_100_100)
    f_tr, f_val = features(train, a.kind), features(val, a.kind)
    tuned = np.asarray(tuned_values(ENV)["action"], float)
    n_act = tuned.size
    x0 = np.concatenate([tuned, np.zeros(n_act * (f_tr.shape[1] - 1))])
    es = cma.CMAEvolutionStrategy(x0, 0.05, {"seed": cma_seed(0), "popsize": 10, "verbose": -9})
    kept, replaced, t0 = x0, 0, time.time()
    for g in range(a.generations):
        xs = es.ask()
        f = composites(xs + [kept], f_tr, train, n_act, generation=g).mean(1)
        es.tell(xs, list(f[:-1]))
        i = int(np.argmin(f))
        replaced += i < len(xs)
        kept = (xs + [kept])[i]
        print(f"generation {g}: {'replaced' if i < len(xs) else 'kept'}, {f[i]:.4f}, {time.time() - t0:.0f} s",
              flush=True)
    probe, ref = composites([kept, x0], f_val, val, n_act)
    d = probe - ref
    out = {"kind": a.kind, "generations": a.generations, "replacements": int(replaced),
           "validation": {"objects": "8,100,000..8,100,099", "probe": float(probe.mean()), "tuned": float(ref.mean()),
                          "difference": float(d.mean()), "half_95": float(1.98 * d.std(ddof=1) / np.sqrt(len(d)))},
           "x": [float(v) for v in kept], "wall_time_s": round(time.time() - t0, 1),
           "command": f"python -m agents.probes.position_start_schedule --kind {a.kind} --generations {a.generations}"}
    print(json.dumps(out["validation"]))
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
