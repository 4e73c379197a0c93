"""Probe: is a hold linear in the object's true parameters worth the hold oracle's headroom?

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/identified_hold.py   # ~5 min

``hold_oracle.py`` finds 0.88 of GripperGrasp-v0's composite headroom for a policy that knows the object from the
first agent step after the touch-down and holds it with a constant action searched on that very object. A policy
has to get there by identifying the object from what it observes after contact and mapping that to hold gains.
This probe bounds the second half with perfect identification and the simplest map: the approach is the shipped
agent's action (LB384G1 seed 0), and from the first agent step after the one in which the first contact began the
hold action is ``clip(b + W f)`` with f the object's TRUE parameters (privileged), centred on their sampling
ranges: (log10 k - 4)/2, log10 p / 2, (log10 m + 0.65)/0.65, (radius - 1.5 cm)/1 cm, (target - 11 N)/9 N.
b and W (30 numbers) are searched by CMA-ES (elitist best kept, sigma 0.3, popsize 12, 20 generations, start b =
the tuned action, W = 0) on the training objects of reset seeds 0..255, then scored on the hold oracle's 50
objects (12,600,000..12,600,049) with the headroom against that set's analog and two-phase oracle. Writes
``identified_hold.json`` beside this file.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import impedance_envs  # noqa: E402,F401  (registers the ids)
from agents import hold_lookup as hl  # noqa: E402
from eval.tune import cma_search, env_timing, evaluate  # noqa: E402
from hold_oracle import ENV, SEEDS, agent_actions, constant, reference_composites  # noqa: E402
from impedance_envs.baselines.tuned import tuned_values  # noqa: E402

TRAIN = list(range(0, 256))


def features(seeds: list[int]) -> np.ndarray:
    """The objects' five centred parameters (:func:`agents.hold_lookup.object_features`)."""
    return hl.object_features(seeds)


def switch_times(rows: list[dict], period: float) -> list[float | None]:
    return [(math.floor(m["first_impact_time"] / period + 1e-9) + 1) * period
            if m["touched"] > 0 and math.isfinite(m["first_impact_time"]) else None for m in rows]


def schedules(x, first, feats, switch):
    n_act = first.shape[1]
    b, w = np.asarray(x[:n_act]), np.asarray(x[n_act:]).reshape(n_act, feats.shape[1])
    out = []
    for a1, f, t in zip(first, feats, switch, strict=True):
        if t is None:
            out.append(constant(a1))
            continue
        a2 = np.clip(b + w @ f, -1, 1)
        out.append({"kind": "two_phase", "action1": [float(v) for v in a1], "action2": [float(v) for v in a2],
                    "switch_time": float(t)})
    return out


def main() -> None:
    t0 = time.time()
    period, _ = env_timing(ENV)
    data = {}
    for name, seeds in (("train", TRAIN), ("heldout", SEEDS)):
        first = agent_actions(seeds)
        rows = evaluate(ENV, [(constant(a), s) for a, s in zip(first, seeds, strict=True)])
        data[name] = (seeds, first, features(seeds), switch_times(rows, period), rows)

    def scores(xs):
        seeds, first, feats, switch, _ = data["train"]
        rows = [(sch, s) for x in xs for sch, s in zip(schedules(x, first, feats, switch), seeds, strict=True)]
        comp = np.array([m["composite"] for m in evaluate(ENV, rows)]).reshape(len(xs), len(seeds))
        return list(comp.mean(axis=1))

    n_act, n_f = data["train"][1].shape[1], data["train"][2].shape[1]
    x0 = np.r_[np.asarray(tuned_values(ENV)["action"], float), np.zeros(n_act * n_f)]
    best, best_score, _ = cma_search(scores, x0, 0.3, 12, 20, 0)
    seeds, first, feats, switch, approach_rows = data["heldout"]
    held = evaluate(ENV, list(zip(schedules(best, first, feats, switch), seeds, strict=True)))
    analog, two_phase = reference_composites()
    comp = {"approach only": float(np.mean([m["composite"] for m in approach_rows])),
            "identified hold": float(np.mean([m["composite"] for m in held]))}
    out = {"train_composite": {"approach only": float(np.mean([m["composite"] for m in data["train"][4]])),
                               "identified hold": float(best_score)},
           "heldout_composite": comp, "analog": analog, "oracle_two_phase": two_phase,
           "headroom": {k: (analog - v) / (analog - two_phase) for k, v in comp.items()},
           "heldout_terms": {name: {"approach only": float(np.mean([m[name] for m in approach_rows])),
                                    "identified hold": float(np.mean([m[name] for m in held]))}
                             for name in ("first_impact_error", "grip_force_error", "success")},
           "parameters": {"b": [float(v) for v in best[:n_act]],
                          "W": np.asarray(best[n_act:]).reshape(n_act, n_f).round(4).tolist()},
           "features": ["(log10 k - 4)/2", "log10 p / 2", "(log10 m + 0.65)/0.65", "(radius - 1.5 cm)/1 cm",
                        "(target - 11 N)/9 N"],
           "search": {"sigma0": 0.3, "popsize": 12, "generations": 20, "train_seeds": [TRAIN[0], TRAIN[-1]]},
           "seconds": round(time.time() - t0, 1)}
    (HERE / "identified_hold.json").write_text(json.dumps(out, indent=1))
    print(json.dumps({k: out[k] for k in ("train_composite", "heldout_composite", "headroom", "heldout_terms",
                                          "seconds")}, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
