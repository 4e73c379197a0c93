"""Probe: the hold oracle's gains looked up from the nearest training object (perfect identification, a
nonparametric map).

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/hold_lookup.py   # ~6 min

``identified_hold.py`` maps the object's true parameters to hold gains linearly and takes little of the hold
oracle's headroom (0.61 -> 0.64 against 0.88). Is the map's form the limit, or do per-object hold gains not
transfer between similar objects? Here ``hold_oracle.search_holds`` runs on the training objects of reset seeds
0..511 (the shipped agent's approach); each of the hold oracle's 50 held-out objects (12,600,000..12,600,049)
then gets the hold action and switch delay of its nearest training object in the centred parameters of
``identified_hold.features`` (log k, log p, log m, radius, target force; Euclidean), or the mean hold action of
its 5 nearest, switched at its own earliest moment plus the neighbour's delay. Privileged (the true parameters);
a bound for what an identifier plus a lookup table could reach. Writes ``hold_lookup.json`` and the training
objects' hold-oracle schedules, ``hold_oracle_train512.json``, beside this file (``--train N``: reset seeds
0..N-1, ``hold_lookup_N.json`` and ``hold_oracle_trainN.json``; ``--first-seed F``: seeds F..F+N-1, ``..._fromF``).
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
from eval.tune import env_timing, evaluate  # noqa: E402
from hold_oracle import ENV, SEEDS, agent_actions, constant, reference_composites, search_holds  # noqa: E402
from identified_hold import features  # noqa: E402

def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--train", type=int, default=512, help="training objects, reset seeds 0..N-1 (default 512)")
    p.add_argument("--first-seed", type=int, default=0, help="the first training reset seed (default 0)")
    args = p.parse_args(argv)
    n_train = args.train
    train_seeds = list(range(args.first_seed, args.first_seed + n_train))
    from_tag = f"_from{args.first_seed}" if args.first_seed else ""
    suffix = ("" if n_train == 512 else f"_{n_train}") + from_tag
    t0 = time.time()
    period, _ = env_timing(ENV)
    first_tr = agent_actions(train_seeds)
    rows_tr = evaluate(ENV, [(constant(a), s) for a, s in zip(first_tr, train_seeds, strict=True)])
    best_tr, early_tr, dec_tr = search_holds(train_seeds, first_tr, rows_tr, 16)
    sched_tr = [dec_tr[o](best_tr[o][0]) for o in range(len(train_seeds))]
    touched = [o for o, e in enumerate(early_tr) if e is not None and sched_tr[o]["kind"] == "two_phase"]
    (HERE / f"hold_oracle_train{n_train}{from_tag}.json").write_text(json.dumps(
        {"seeds": [train_seeds[0], train_seeds[-1]], "approach": "shipped agent (LB384G1 seed 0)",
         "objects": [{"seed": s, "earliest_switch_s": early_tr[o], "schedule": sched_tr[o],
                      "composite": best_tr[o][2]["composite"], "approach_composite": rows_tr[o]["composite"]}
                     for o, s in enumerate(train_seeds)]}))
    f_tr = features(train_seeds)[touched]
    hold_tr = np.array([sched_tr[o]["action2"] for o in touched])
    delay_tr = np.array([sched_tr[o]["switch_time"] - early_tr[o] for o in touched])

    first = agent_actions(SEEDS)
    rows = evaluate(ENV, [(constant(a), s) for a, s in zip(first, SEEDS, strict=True)])
    _, early, _ = search_holds(SEEDS, first, rows, 0)  # the earliest switch per object (no search)
    f_he = features(SEEDS)
    out = {"train_hold_oracle_composite": float(np.mean([b[2]["composite"] for b in best_tr])),
           "train_approach_composite": float(np.mean([m["composite"] for m in rows_tr]))}
    results = {}
    for k in (1, 5):
        scheds = []
        for o in range(len(SEEDS)):
            if early[o] is None:
                scheds.append(constant(first[o]))
                continue
            near = np.argsort(np.linalg.norm(f_tr - f_he[o], axis=1))[:k]
            t = early[o] + float(np.median(delay_tr[near]))
            scheds.append({"kind": "two_phase", "action1": [float(v) for v in first[o]],
                           "action2": [float(v) for v in hold_tr[near].mean(axis=0)],
                           "switch_time": float(round(t / period) * period)})
        held = evaluate(ENV, list(zip(scheds, SEEDS, strict=True)))
        results[f"nearest {k}"] = held
    analog, two_phase = reference_composites()
    comp = {"approach only": float(np.mean([m["composite"] for m in rows]))}
    comp.update({k: float(np.mean([m["composite"] for m in v])) for k, v in results.items()})
    out.update({"heldout_composite": comp, "analog": analog, "oracle_two_phase": two_phase,
                "headroom": {k: (analog - v) / (analog - two_phase) for k, v in comp.items()},
                "heldout_success": {k: float(np.mean([m["success"] for m in v])) for k, v in results.items()},
                "train_objects_touched": len(touched), "seconds": round(time.time() - t0, 1)})
    (HERE / f"hold_lookup{suffix}.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
