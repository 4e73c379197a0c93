"""Probe: how much of GripperGrasp-v0's first-impact error can the target force buy at all?

    PYTHONPATH=. python agents/zoo/GripperGrasp-v0/probes/target_force_bins.py [bin ...]   # from the checkout

Before the first contact every policy's actions are a function of the target force alone (the only entry of the
observation that differs between objects before anything is touched; the Grasp env has no sensor noise by default),
and the written reason for this probe was that the first impact is over inside the agent step in which contact
begins (``impact_rise.py``; corrected since: on 92 % of the objects the first-impact peak comes later, while the
fingers squeeze, so the gains after the touch-down decide most of it). What this probe measures stands: the
first-impact error of the best schedule of the target force alone, bounded from below within one class, one
constant gain vector per band of target force, searched for the
first-impact error ALONE (no guard: settling and grip force are free to get worse, so the number is more than any
policy that keeps the guards can have): CMA-ES (``eval.tune.cma_search``, elitist from the tuned action, sigma 0.2,
popsize 8, 15 generations) on the training objects of reset seeds 0..1535 whose sampled target force falls in
the band, then the band's gains and tuned on the held-out objects of reset seeds 12,200,000..12,201,535 in the same
band (paired; a settle time that never came counts as the 0.5 s episode, as in eval.compare). Six bands of 3 N
over the 2-20 N range. Writes ``target_force_bins.json`` beside it (with band arguments, e.g. ``0 2 4`` and
``1 3 5`` in two shells, ``target_force_bins_0_2_4.json`` ...; ``--from-json <those files>`` merges them and
evaluates the saved gains again on the held-out objects) and prints the table.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401  (registers the ids)
from eval.compare import env_period
from eval.tune import cma_search, evaluate
from impedance_envs.baselines.tuned import tuned_values

ENV = "impedance_envs/GripperGrasp-v0"
HERE = Path(__file__).resolve().parent
BANDS = [(2.0, 5.0), (5.0, 8.0), (8.0, 11.0), (11.0, 14.0), (14.0, 17.0), (17.0, 20.0)]
TRAIN, HELD = range(0, 1536), range(12_200_000, 12_201_536)


def constant(a) -> dict:
    return {"kind": "constant", "action": [float(v) for v in a]}


def targets(seeds, tuned) -> tuple[np.ndarray, list[dict]]:
    rows = evaluate(ENV, [(constant(tuned), s) for s in seeds])
    return np.array([m["target_force"] for m in rows]), rows


def paired(a: np.ndarray, b: np.ndarray) -> dict:
    d = a - b
    h = 1.96 * d.std(ddof=1) / np.sqrt(len(d))
    return {"mean": float(d.mean()), "ci95": [float(d.mean() - h), float(d.mean() + h)], "n": int(len(d))}


#: the env's episode [s]: a settle time that never came counts as the whole episode (as eval.compare caps it)
DURATION = gym.spec(ENV).max_episode_steps * env_period(gym.make(ENV))


def tuned_action() -> np.ndarray:
    return np.array(tuned_values(ENV)["action"])


def metric(row: dict, name: str) -> float:
    if name == "settle_time_capped":
        return row["settle_time"] if np.isfinite(row["settle_time"]) else DURATION
    return row[name]


def heldout(results: dict, f_held: np.ndarray, held_tuned: list[dict]) -> None:
    """Add each band's held-out comparison (its gains against tuned, paired, on the held-out objects in the band)."""
    for res in results.values():
        lo, hi = res["band_N"]
        he = [i for i, f in enumerate(f_held) if lo <= f < hi]
        rows = evaluate(ENV, [(constant(res["action"]), HELD[i]) for i in he])
        res["n_heldout"] = len(he)
        for m in ("first_impact_error", "settle_time_capped", "grip_force_error", "composite", "success"):
            mine = np.array([metric(r, m) for r in rows])
            ref = np.array([metric(held_tuned[i], m) for i in he])
            res[m] = {"tuned": float(ref.mean()), "band_gains": float(mine.mean()), "paired": paired(mine, ref)}


def main(which: list[int]) -> None:
    tuned = tuned_action()
    f_train, _ = targets(TRAIN, tuned)
    f_held, held_tuned = targets(HELD, tuned)
    out = {}
    for b in which:
        lo, hi = BANDS[b]
        t0 = time.time()
        tr = [s for s, f in zip(TRAIN, f_train, strict=True) if lo <= f < hi]

        def scores(xs, tr=tr):  # every candidate on every training object of the band, one batched rollout
            rows = evaluate(ENV, [(constant(x), s) for x in xs for s in tr])
            fi = np.array([m["first_impact_error"] for m in rows]).reshape(len(xs), len(tr))
            return list(fi.mean(axis=1))

        def score(x):
            return float(scores([x])[0])

        best, best_score, _ = cma_search(scores, tuned, 0.2, 8, 15, 0)
        res = {"band_N": [lo, hi], "n_train": len(tr), "action": [float(v) for v in best],
               "train_first_impact": best_score, "train_first_impact_tuned": score(tuned), "seconds": time.time() - t0}
        out[str(b)] = res
    heldout(out, f_held, held_tuned)
    for b, res in out.items():
        print(b, json.dumps(res), flush=True)
    tag = "" if len(which) == len(BANDS) else "_" + "_".join(map(str, which))
    name = f"target_force_bins{tag}.json"
    (HERE / name).write_text(json.dumps(out, indent=1))


def reevaluate(paths: list[str]) -> None:
    """``--from-json A.json B.json ...``: the saved bands' gains evaluated again on the held-out objects (no
    search), merged into ``target_force_bins.json``."""
    tuned = tuned_action()
    f_held, held_tuned = targets(HELD, tuned)
    out = {}
    for p in paths:
        out.update(json.loads(Path(p).read_text()))
    out = dict(sorted(out.items(), key=lambda kv: int(kv[0])))
    heldout(out, f_held, held_tuned)
    (HERE / "target_force_bins.json").write_text(json.dumps(out, indent=1))
    for b, res in out.items():
        print(b, res["band_N"], {m: (round(res[m]["tuned"], 3), round(res[m]["paired"]["mean"], 3),
                                     [round(x, 3) for x in res[m]["paired"]["ci95"]])
                                 for m in ("first_impact_error", "settle_time_capped", "grip_force_error",
                                           "composite")})


if __name__ == "__main__":
    if sys.argv[1:2] == ["--from-json"]:
        reevaluate(sys.argv[2:])
    else:
        main([int(a) for a in sys.argv[1:]] or list(range(len(BANDS))))
