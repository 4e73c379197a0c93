"""Probe: recipe HLR5 with the mean of its three seeds' estimates (one policy), on the four evaluation sets.

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/estimate_ensemble.py   # ~3 min
    (after command_hlr5.txt for seeds 0, 1, 2: runs/hlr5_s{0,1,2}/policy.json)

HLR5's three seeds differ only in the MLP's initialization and differ by up to 0.07 of headroom on one set. Here
each seed, and the mean of the three MLPs' estimates (the same table, rule and k), play the first 50 objects of the
probes' development set (12,600,000+) and of the four sets the identification recipes were judged on (12,800,000+,
12,900,000+, 13,000,000+, 13,100,000+), as the policy plays them (the approach's constant action, the detection,
the window's features, the robust rule); headroom against analog and the two-phase oracle of each set's committed
oracle subset (the probes' reference for the development set), pooled over the four. Writes
``estimate_ensemble.json`` beside this file.
"""

from __future__ import annotations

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
from eval.tune import env_timing, evaluate  # noqa: E402
from hold_oracle import ENV, agent_actions, reference_composites  # noqa: E402
from robust_lookup import switch_steps  # noqa: E402

ROOT = HERE.parents[3]
POLICIES = [ROOT / "runs" / f"hlr5_s{s}" / "policy.json" for s in (0, 1, 2)]
#: the evaluation sets: (first reset seed, the committed oracle subset with analog's and the oracle's rows)
SETS = {12_800_000: "report_hl2048", 12_900_000: "report_hl4096", 13_000_000: "report_hlr5",
        13_100_000: "report_hlw12"}


def references(base: int) -> tuple[list[float], list[float]]:
    res = json.loads((HERE.parent / SETS[base] / "oracle_subset" / "results.json").read_text())["policies"]
    return ([r["metrics"]["composite"] for r in res["analog"]["rows"]],
            [r["metrics"]["composite"] for r in res["oracle"]["rows"]])


def set_headroom(base: int, comps: dict, pooled: dict) -> dict:
    """Each variant's headroom on set ``base`` (its 50 composites in ``comps``) against analog and the two-phase
    oracle of the set's committed oracle subset (the probes' reference for the development set); the four
    evaluation sets' composites, analog's and the oracle's are added to ``pooled``."""
    if base in SETS:
        analog, oracle = references(base)
        for n, v in comps.items():
            pooled.setdefault(n, []).extend(v)
        pooled.setdefault("analog", []).extend(analog)
        pooled.setdefault("oracle", []).extend(oracle)
        a, o_ = float(np.mean(analog)), float(np.mean(oracle))
    else:
        a, o_ = reference_composites()
    return {n: round((a - float(np.mean(v))) / (a - o_), 4) for n, v in comps.items()}


def row_composites(rows: dict, n: int) -> dict:
    """Each variant's ``n`` composites: ``rows`` maps a variant to its (schedule, reset seed) rows, all played in one
    batched evaluation (``eval.tune.evaluate``)."""
    names = list(rows)
    res = evaluate(ENV, [r for name in names for r in rows[name]], chunk=2048)
    return {name: [m["composite"] for m in res[i * n:(i + 1) * n]] for i, name in enumerate(names)}


def write_output(out: dict, pooled: dict, path: Path, t0: float | None = None) -> None:
    """The probe's end: the pooled headroom (when the four evaluation sets ran), the wall time since ``t0`` (if
    given), ``out`` as JSON to ``path`` and to stdout."""
    if pooled:
        out["pooled over the four evaluation sets"] = pooled_headroom(pooled)
    if t0 is not None:
        out["wall_s"] = round(time.time() - t0)
    path.write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


def pooled_headroom(pooled: dict) -> dict:
    """Each variant's headroom over the four evaluation sets' 200 objects (:func:`set_headroom`'s ``pooled``)."""
    a, o_ = float(np.mean(pooled["analog"])), float(np.mean(pooled["oracle"]))
    return {n: round((a - float(np.mean(v))) / (a - o_), 4) for n, v in pooled.items() if n not in ("analog", "oracle")}


def main() -> None:
    for p in POLICIES:
        if not p.is_file():
            raise SystemExit(f"{p}: missing; run command_hlr5.txt for seeds 0, 1, 2 first")
    period, _ = env_timing(ENV)
    ds = [hl.load_fitted(p) for p in POLICIES]
    d = ds[0]
    table = hl.table_arrays(d)
    force_per_amp = float(gym.make(ENV).unwrapped.params.force_per_amp)
    variants = {"seed 0": [0], "seed 1": [1], "seed 2": [2], "mean of the three estimates": [0, 1, 2]}
    out, pooled = {}, {}
    for base in (12_600_000, *SETS):
        seeds = list(range(base, base + 50))
        first = agent_actions(seeds)
        trace = hl.constant_action_traces(seeds, first)
        steps = switch_steps(trace, d)
        feats = {o: hl.window_features(trace[o], s - 1 - d["window"], d["window"], period, force_per_amp)
                 for o, s in enumerate(steps) if s is not None}
        comps = {}
        for name, members in variants.items():
            def choose(o, members=members, feats=feats):
                est = np.mean([hl.mlp_predict(ds[m]["mlp"], feats[o])[0] for m in members], axis=0)
                return hl.lookup_hold(table, est, d["k"], d.get("rule", "mean"))
            scheds = [hl.played_schedule(first[o], None if steps[o] is None else choose(o), steps[o], period)
                      for o in range(len(seeds))]
            comps[name] = [m["composite"] for m in evaluate(ENV, list(zip(scheds, seeds, strict=True)))]
        out[str(base)] = set_headroom(base, comps, pooled)
        print(base, out[str(base)], flush=True)
    out["pooled over the four evaluation sets"] = pooled_headroom(pooled)
    (HERE / "estimate_ensemble.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
