"""Probe: the neighbours found among the training objects' out-of-fold ESTIMATES instead of their true parameters.

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/estimated_keys.py   # ~8 min

HLR5 / HLW12 (``agents.hold_lookup``) look the estimate up among the training objects' TRUE (log k, radius,
target): the k nearest are the objects the estimate is closest to, not the objects that would have given this
estimate. Here each training object's key is its out-of-fold estimate (the policy's MLP fitted on 4 of 5 folds of
the training objects, ``agents.hold_lookup.fit_mlp`` with seed 0, predicting the fifth), so the nearest are the
training objects the estimator confuses with the one at hand, and the cost table's rows (each object played with
its 24 nearest objects' hold actions at the policy's switch, ``agents.hold_lookup.cost_table``) are taken in that
key too. Played as the policy plays (the approach's constant action, the detection, the window's features, the
policy's own MLP for the estimate) on the probes' 50 development objects and on the first 50 of the four sets the
identification recipes were judged on, with rules robust k = 5 and wide k = 8, 12, 16 and both keys; headroom
against each set's committed oracle subset, pooled over the four. Holds: ``hold_oracle_train2048_policystep.json``;
the policy's MLP and detector: recipe HLR5 seed 0's fit (``runs/hlr5_s0/policy.json``, ``command_hlr5.txt``).
Writes ``estimated_keys.json`` beside this file.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import impedance_envs  # noqa: E402,F401  (registers the ids)
from agents import hold_lookup as hl  # noqa: E402
from estimate_ensemble import SETS, references  # noqa: E402
from eval.tune import env_timing, evaluate  # noqa: E402
from hold_oracle import ENV, agent_actions, constant, reference_composites  # noqa: E402
from robust_lookup import switch_steps, two_phase  # noqa: E402

ROOT = HERE.parents[3]
POLICY = ROOT / "runs" / "hlr5_s0" / "policy.json"
TRAIN = HERE / "hold_oracle_train2048_policystep.json"
FOLDS = 5
RULES = {"robust k=5": (5, False), "wide k=8": (8, True), "wide k=12": (12, True), "wide k=16": (16, True)}


def out_of_fold_keys(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Each row's estimate by the MLP fitted on the other folds (row i in fold i % FOLDS)."""
    fold = np.arange(len(x)) % FOLDS
    out = np.empty_like(y)
    for f in range(FOLDS):
        m = hl.fit_mlp(x[fold != f], y[fold != f], 0)
        out[fold == f] = hl.mlp_predict(m, x[fold == f])
    return out


def main() -> None:
    if not POLICY.is_file():
        raise SystemExit(f"{POLICY}: missing; run command_hlr5.txt for seed 0 first")
    period, _ = env_timing(ENV)
    d = hl.load_fitted(POLICY)
    force_per_amp = float(gym.make(ENV).unwrapped.params.force_per_amp)
    objs, seeds, first, holds = hl.training_objects([TRAIN])
    true = hl.object_parameters(seeds)
    trace = hl.constant_action_traces(seeds, first)
    steps = switch_steps(trace, d)
    used = [i for i, s in enumerate(steps) if s is not None]
    x = np.array([hl.window_features(trace[i], steps[i] - 1 - d["window"], d["window"], period, force_per_amp)
                  for i in used])
    est_keys = true.copy()  # objects the policy never holds (no window, no estimate) keep their true key
    est_keys[used] = out_of_fold_keys(x, true[used])
    err = ((est_keys[used] - true[used]) ** 2).sum(axis=0)
    r2 = 1 - err / ((true[used] - true[used].mean(axis=0)) ** 2).sum(axis=0)
    tables = {"true keys": (true, np.asarray(d["table"]["neighbours"]), np.array(d["table"]["costs"], dtype=float)),
              "out-of-fold estimates": (est_keys, *hl.cost_table(seeds, first, holds, est_keys, steps, 24, period))}
    out = {"out_of_fold_r2": [round(float(v), 3) for v in r2], "sets": {}}
    pooled = {}
    for base in (12_600_000, *SETS):
        s_seeds = list(range(base, base + 50))
        s_first = agent_actions(s_seeds)
        s_trace = hl.constant_action_traces(s_seeds, s_first)
        s_steps = switch_steps(s_trace, d)
        est = {o: hl.mlp_predict(d["mlp"], hl.window_features(s_trace[o], s - 1 - d["window"], d["window"], period,
                                                               force_per_amp))[0]
               for o, s in enumerate(s_steps) if s is not None}
        if base in SETS:
            analog, oracle = references(base)
            pooled.setdefault("analog", []).extend(analog)
            pooled.setdefault("oracle", []).extend(oracle)
            a, o_ = float(np.mean(analog)), float(np.mean(oracle))
        else:
            a, o_ = reference_composites()
        res = {}
        for tname, (keys, nbr, cost) in tables.items():
            for rname, (k, wide) in RULES.items():
                def choose(o, keys=keys, nbr=nbr, cost=cost, k=k, wide=wide, est=est):
                    near = np.argsort(np.linalg.norm(keys - est[o], axis=1), kind="stable")[:k]
                    return holds[hl.robust_choice(near, nbr, cost, wide=wide)]
                scheds = [constant(s_first[o]) if s_steps[o] is None else
                          two_phase(s_first[o], choose(o), s_steps[o], period) for o in range(len(s_seeds))]
                comps = [m["composite"] for m in evaluate(ENV, list(zip(scheds, s_seeds, strict=True)))]
                name = f"{tname}, {rname}"
                res[name] = round((a - float(np.mean(comps))) / (a - o_), 4)
                if base in SETS:
                    pooled.setdefault(name, []).extend(comps)
        out["sets"][str(base)] = res
        print(base, res, flush=True)
    a, o_ = float(np.mean(pooled.pop("analog"))), float(np.mean(pooled.pop("oracle")))
    out["pooled over the four evaluation sets"] = {k: round((a - float(np.mean(v))) / (a - o_), 4)
                                                   for k, v in pooled.items()}
    (HERE / "estimated_keys.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
