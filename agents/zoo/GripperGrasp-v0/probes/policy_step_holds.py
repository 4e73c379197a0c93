"""Probe: the training objects' hold oracle re-searched with the switch where the policy switches.

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/policy_step_holds.py   # ~10 min
    (after robust_lookup.py, whose cost table gives one of the starts)

``hold_oracle_train2048.json`` searched each training object's hold action together with its switch time (from the
first agent step after the touch-down, up to 0.25 s later). ``agents.hold_lookup`` switches at its own step, the
detection plus one plus the window (``robust_lookup.py``, ``switch_steps``): played there, an object's own
hold-oracle action scores 2.120 on average against its 1.717 at its own switch, and the best of its 24 neighbours'
actions 1.868 (``robust_lookup.json``). Here the hold action alone is searched per training object with the switch
fixed at the policy's step (recipe HL2048 seed 0's detector and window; ``eval.oracle.lockstep_cma``: popsize 8, 16
generations, sigma 0.3; starts: its hold-oracle action, the best of its neighbours' in ``robust_lookup_costs.npz``,
the approach action, the tuned action). Privileged, as the hold oracle (a training target). Objects the detector
never finds keep their hold-oracle schedule (the policy never holds them, but they are neighbours of objects it
does). Writes ``hold_oracle_train2048_policystep.json`` beside this file, in the format of
``hold_oracle_train2048.json`` (``agents.hold_lookup`` fits on it). ``--train F``: another hold-oracle training file
beside this one (e.g. ``hold_oracle_train2048_from2048.json``, seeds 2048..4095); its neighbours' start is taken from
a cost table made here on its own objects (``agents.hold_lookup.cost_table``, M = 24, ~3 min more); writes
``<F's stem>_policystep.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import impedance_envs  # noqa: E402,F401  (registers the ids)
from agents import hold_lookup as hl  # noqa: E402
from eval.oracle import lockstep_cma  # noqa: E402
from eval.tune import env_timing  # noqa: E402
from hold_oracle import ENV  # noqa: E402
from impedance_envs.baselines.tuned import tuned_values  # noqa: E402
from robust_lookup import TRAIN, hl2048_policy, switch_steps, two_phase  # noqa: E402

POPSIZE, GENERATIONS, SIGMA0 = 8, 16, 0.3


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--train", default=TRAIN.name, help=f"a hold-oracle training file beside this one ({TRAIN.name})")
    train = HERE / p.parse_args(argv).train
    t0 = time.time()
    period, _ = env_timing(ENV)
    d = hl2048_policy()
    objs, seeds, first, holds = hl.training_objects([train])
    steps = switch_steps(hl.constant_action_traces(seeds, first), d)
    if train == TRAIN:
        costs = np.load(HERE / "robust_lookup_costs.npz")
        assert list(costs["seeds"]) == seeds
        nbr, cost = costs["nbr"], costs["cost"]
    else:
        nbr, cost = hl.cost_table(seeds, first, holds, hl.object_parameters(seeds), steps, 24, period)
    tuned = np.array(tuned_values(ENV)["action"], dtype=np.float64)
    held = [i for i, s in enumerate(steps) if s is not None]

    def decoder(i):
        def decode(x):
            return two_phase(first[i], np.clip(np.asarray(x, float), -1, 1), steps[i], period)
        return decode

    x0 = [holds[i] for i in held]
    extra = [[holds[nbr[i, int(np.nanargmin(cost[i]))]], first[i].astype(float), tuned] for i in held]
    best = lockstep_cma([seeds[i] for i in held], x0, [decoder(i) for i in held], ENV, POPSIZE, GENERATIONS, 0,
                        SIGMA0, extra=extra)
    found = dict(zip(held, best, strict=True))
    out = []
    for i, o in enumerate(objs):
        if i in found:
            x, score, _ = found[i]
            out.append({"seed": o["seed"], "earliest_switch_s": o["earliest_switch_s"],
                        "schedule": decoder(i)(x), "composite": score,
                        "approach_composite": o["approach_composite"], "policy_step": steps[i]})
        else:  # never detected by the policy (it plays the approach throughout): the hold oracle's schedule kept,
            out.append(dict(o, policy_step=None))  # a neighbour of objects it does detect
    summary = {"held": len(held), "own_hold_oracle_at_policy_step": float(np.nanmean(cost[held, 0])),
               "best_neighbour_at_policy_step": float(np.mean(np.nanmin(cost[held], axis=1))),
               "searched_at_policy_step": float(np.mean([found[i][1] for i in held])),
               "search": {"popsize": POPSIZE, "generations": GENERATIONS, "sigma0": SIGMA0},
               "seconds": round(time.time() - t0, 1)}
    (HERE / f"{train.stem}_policystep.json").write_text(json.dumps(
        {"seeds": [seeds[0], seeds[-1]], "approach": "shipped agent (LB384G1 seed 0)",
         "switch": "the policy's step (agents.hold_lookup: detection + 1 + window, the shipped policy's detector)",
         "summary": summary, "objects": out}))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
