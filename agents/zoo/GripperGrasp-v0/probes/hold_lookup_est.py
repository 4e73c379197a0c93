"""Probe: the object identified from the observations after the touch-down, then the hold looked up.

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/hold_lookup_est.py   # ~1 min
    (after hold_lookup.py, whose hold_oracle_train512.json it reads)

``hold_lookup.py``: with the TRUE object parameters the mean of the 5 nearest training objects' hold-oracle actions
reaches 0.70 of the composite headroom; ``hold_lookup_obs.py``: one raw observation as the key does not identify the
object (0.59-0.63). Here the parameters are estimated: a ridge regression (numpy, the penalty chosen by 5-fold
cross-validation on the training objects) from the ``w`` observations after the contact step (entries 0-11 of
each: positions, velocity and acceleration estimates, currents, voltages, commands; a squeeze stiffness of each,
the measured grip force over half the closing of the measured width since the touch-down; plus the target force
and the contact time) to the five centred parameters of ``identified_hold.features``, fitted on the 512 training objects
(reset seeds 0..511, the shipped agent's approach); each held-out object's estimate is then the key of the
5-nearest lookup in the training objects' true parameters (all five, or log k, radius and target force only:
with the true values that key reaches 0.71), and the hold starts at the step after the window.
What is still privileged: the training labels (the objects' parameters, as any supervised identifier has) and the
moment of the touch-down (the contact's agent step, from the env's ``first_impact_time``). Scored on the hold
oracle's 50 objects (12,600,000..12,600,049). Writes ``hold_lookup_est.json`` beside this file, with the structure
of the hold oracle's own schedules there (:func:`hold_oracle_structure`); ``--train N`` reads
``hold_oracle_trainN.json`` (``hold_lookup.py --train N``) and writes ``hold_lookup_est_N.json``;
``--estimator mlp`` fits a small MLP (:func:`mlp`) instead of the ridge regression (``..._mlp.json``);
(The MLP's numbers depend on the threads it runs with: under ``NUMBA_NUM_THREADS=1`` instead of 2 the
``--train 2048 --estimator mlp --detector current`` rows shift by up to 0.05 of headroom.) ``--detector current``
takes the touch-down's step from the observations (:func:`detected_step`) instead of the
env's first-impact time, for the training and the held-out objects alike (``..._current.json``; the
``true_parameters`` rows keep the privileged step).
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
from hold_lookup_obs import approach_episodes, training_set  # noqa: E402
from hold_oracle import ENV, SEEDS, agent_actions, constant, reference_composites  # noqa: E402
from identified_hold import features  # noqa: E402
from agents import hold_lookup as hl  # noqa: E402
from impedance_envs.gripper.params import GripperParams  # noqa: E402

FORCE_PER_AMP = GripperParams().force_per_amp  # Km/rg [N/A]
#: the observable touch-down detector of ``--detector current`` (agents.hold_lookup's default, whose docstring says
#: why: above the approach's own largest current, ``contact_signals.py``)
CURRENT_THRESHOLD = 0.055
#: lookup keys: the estimated parameters' columns (of identified_hold.features) the nearest neighbours are found in
KEYS = {"all five": [0, 1, 2, 3, 4], "log k, radius, target": [0, 3, 4]}

WINDOWS = (2, 5, 10, 20)
K = 5
PENALTIES = (1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0)


def window_features(obs: np.ndarray, c: int | None, w: int, period: float) -> np.ndarray | None:
    """:func:`agents.hold_lookup.window_features` with this env's Km/rg (one source of the features)."""
    return hl.window_features(obs, c, w, period, FORCE_PER_AMP)


def detected_step(obs: np.ndarray) -> int | None:
    """:func:`agents.hold_lookup.detected_step` at CURRENT_THRESHOLD."""
    return hl.detected_step(obs, CURRENT_THRESHOLD)


def ridge(x: np.ndarray, y: np.ndarray, lam: float):
    mu, sd = x.mean(axis=0), x.std(axis=0) + 1e-9
    z = np.c_[(x - mu) / sd, np.ones(len(x))]
    reg = lam * np.eye(z.shape[1])
    reg[-1, -1] = 0.0
    coef = np.linalg.solve(z.T @ z + reg, z.T @ y)
    return lambda q: np.c_[(np.atleast_2d(q) - mu) / sd, np.ones(len(np.atleast_2d(q)))] @ coef


def mlp(x: np.ndarray, y: np.ndarray, seed: int = 0):
    """:func:`agents.hold_lookup.fit_mlp` (the policy's estimator) as a predictor: the nonlinear alternative to
    :func:`ridge`."""
    m = hl.fit_mlp(x, y, seed)
    return lambda q: hl.mlp_predict(m, q)


def cv_penalty(x: np.ndarray, y: np.ndarray, folds: int = 5) -> float:
    idx = np.arange(len(x)) % folds
    err = {}
    for lam in PENALTIES:
        e = 0.0
        for f in range(folds):
            fit = ridge(x[idx != f], y[idx != f], lam)
            e += float(((fit(x[idx == f]) - y[idx == f]) ** 2).sum())
        err[lam] = e
    return min(err, key=err.get)


def hold_oracle_structure() -> dict:
    """What the hold oracle's schedules on the 50 objects (``hold_oracle_agent.json``) look like: its switch after
    the earliest moment (median, 10th-90th percentile [s]) and, per action entry, the R^2 of a linear fit of its
    hold action in the object's centred parameters and each parameter's correlation with it."""
    objs = [o for o in json.loads((HERE / "hold_oracle_agent.json").read_text())["objects"]
            if o["schedule"]["kind"] == "two_phase"]
    x = features([o["seed"] for o in objs])
    y = np.array([o["schedule"]["action2"] for o in objs])
    delay = np.array([o["schedule"]["switch_time"] - o["earliest_switch_s"] for o in objs])
    a = np.c_[x, np.ones(len(x))]
    names = ["log k", "log p", "log m", "radius", "target"]
    fits = {}
    for j, entry in enumerate("abcef"):
        coef = np.linalg.lstsq(a, y[:, j], rcond=None)[0]
        r2 = 1.0 - ((a @ coef - y[:, j]) ** 2).sum() / ((y[:, j] - y[:, j].mean()) ** 2).sum()
        fits[entry] = {"mean": round(float(y[:, j].mean()), 3), "r2": round(float(r2), 3),
                       "correlation": {n: round(float(np.corrcoef(x[:, i], y[:, j])[0, 1]), 2)
                                       for i, n in enumerate(names)}}
    return {"objects": len(objs), "switch_delay_s": {"median": float(np.median(delay)),
                                                     "p10_p90": [float(v) for v in np.percentile(delay, [10, 90])]},
            "hold_action_fit": fits}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--train", type=int, default=512, help="the hold oracle's training objects to read, "
                   "hold_oracle_train<N>.json (default 512)")
    p.add_argument("--estimator", choices=("ridge", "mlp"), default="ridge")
    p.add_argument("--detector", choices=("privileged", "current"), default="privileged",
                   help="the touch-down's step: the env's first_impact_time, or detected_step from the observations")
    args = p.parse_args(argv)
    n_train = args.train
    t0 = time.time()
    period, _ = env_timing(ENV)
    train, tr_seeds, tr_first = training_set(n_train)
    _, tr_obs, tr_c = approach_episodes(tr_seeds, tr_first, period)
    tr_true = features(tr_seeds)
    he_first = agent_actions(SEEDS)
    he_rows, he_obs, he_c = approach_episodes(SEEDS, he_first, period)
    he_true = features(SEEDS)
    detection = None
    if args.detector == "current":  # the windows (and the holds) start at the observable detection instead
        det = [detected_step(o) for o in tr_obs]
        touched = [o for o, c in enumerate(tr_c) if c is not None]
        lag = np.array([det[o] - tr_c[o] for o in touched if det[o] is not None])
        detection = {"training_objects_touched": len(touched), "early": int((lag < 0).sum()),
                     "never": sum(1 for o in touched if det[o] is None),
                     "lag_steps_p50_p90_max": [float(v) for v in np.percentile(lag[lag >= 0], [50, 90, 100])]}
        tr_c = det
        he_c = [detected_step(o) for o in he_obs]
    analog, two_phase = reference_composites()
    approach = float(np.mean([m["composite"] for m in he_rows]))
    out = {"approach_only": approach, "approach_headroom": (analog - approach) / (analog - two_phase),
           "analog": analog, "oracle_two_phase": two_phase, "k": K, "windows": {}}
    for w in WINDOWS:
        usable = [o for o in range(len(train)) if train[o]["schedule"]["kind"] == "two_phase"
                  and window_features(tr_obs[o], tr_c[o], w, period) is not None]
        x = np.array([window_features(tr_obs[o], tr_c[o], w, period) for o in usable])
        y = tr_true[usable]
        if args.estimator == "ridge":
            lam = cv_penalty(x, y)
            fit = ridge(x, y, lam)
        else:
            lam, fit = None, mlp(x, y)
        hold_tr = np.array([train[o]["schedule"]["action2"] for o in usable])
        est, true = {}, {}
        for o in range(len(SEEDS)):
            q = window_features(he_obs[o], he_c[o], w, period)
            if q is not None:
                est[o], true[o] = fit(q)[0], he_true[o]
        e_arr, t_arr = np.array(list(est.values())), np.array(list(true.values()))
        r2 = 1.0 - ((e_arr - t_arr) ** 2).sum(axis=0) / ((t_arr - t_arr.mean(axis=0)) ** 2).sum(axis=0)
        res = {"penalty": lam, "heldout_r2": dict(zip(["log k", "log p", "log m", "radius", "target"],
                                                      [round(float(v), 3) for v in r2], strict=True))}
        for key, cols in KEYS.items():
            scheds = []
            for o in range(len(SEEDS)):
                if o not in est:
                    scheds.append(constant(he_first[o]))
                    continue
                near = np.argsort(np.linalg.norm(y[:, cols] - est[o][cols], axis=1))[:K]
                scheds.append({"kind": "two_phase", "action1": [float(v) for v in he_first[o]],
                               "action2": [float(v) for v in hold_tr[near].mean(axis=0)],
                               "switch_time": float((he_c[o] + 1 + w) * period)})
            held = evaluate(ENV, list(zip(scheds, SEEDS, strict=True)))
            comp = float(np.mean([m["composite"] for m in held]))
            res[key] = {"composite": comp, "headroom": (analog - comp) / (analog - two_phase),
                        "success": float(np.mean([m["success"] for m in held]))}
        out["windows"][str(w)] = res
    # the same lookups keyed by the TRUE parameters, the hold from the first step after the contact step plus the
    # neighbours' median switch delay (as hold_lookup.py): the value of perfect identification per key
    usable = [o for o in range(len(train)) if train[o]["schedule"]["kind"] == "two_phase"]
    y, hold_tr = tr_true[usable], np.array([train[o]["schedule"]["action2"] for o in usable])
    delay = np.array([train[o]["schedule"]["switch_time"] - train[o]["earliest_switch_s"] for o in usable])
    out["true_parameters"] = {}
    for key, cols in KEYS.items():
        scheds = []
        for o in range(len(SEEDS)):
            if he_c[o] is None:
                scheds.append(constant(he_first[o]))
                continue
            near = np.argsort(np.linalg.norm(y[:, cols] - he_true[o, cols], axis=1))[:K]
            t = (he_c[o] + 1) * period + float(np.median(delay[near]))
            scheds.append({"kind": "two_phase", "action1": [float(v) for v in he_first[o]],
                           "action2": [float(v) for v in hold_tr[near].mean(axis=0)],
                           "switch_time": float(round(t / period) * period)})
        held = evaluate(ENV, list(zip(scheds, SEEDS, strict=True)))
        comp = float(np.mean([m["composite"] for m in held]))
        out["true_parameters"][key] = {"composite": comp, "headroom": (analog - comp) / (analog - two_phase)}
    out["hold_oracle_structure"] = hold_oracle_structure()
    out["seconds"] = round(time.time() - t0, 1)
    suffix = (("" if n_train == 512 else f"_{n_train}") + ("" if args.estimator == "ridge" else f"_{args.estimator}")
              + ("" if args.detector == "privileged" else f"_{args.detector}"))
    out["estimator"], out["detector"], out["detection_on_training_objects"] = args.estimator, args.detector, detection
    (HERE / f"hold_lookup_est{suffix}.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
