"""Probe: a second estimate and look-up once the second finger has touched (not the true parameters).

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/second_lookup.py   # ~10 min
    (after command_hle8.txt for seed 0: runs/hle8_s0/policy.json)

``delayed_identification.py --policy <HLE8>`` bounded it: HLE8's hold from its switch, then the rule's hold for the
TRUE parameters 10 / 30 / 60 ms later, pooled 0.733 / 0.731 / 0.728 against HLE8's 0.717 -- the radius, most of the
estimate's error, shows only when the second finger touches (a median 49 ms after the detection, 29 ms after the
switch). Here the later hold is looked up (the same table and rule) for a second estimate: an MLP (as HLE8's: two
tanh layers of 64, 2000 epochs) on the first window's features and those of the ``--window`` observations ending
``--delay`` steps after the switch, played with HLE8's own hold from the switch; fitted on the table's objects and
the 14,336 estimator objects of HLE8 (reset seeds 30,000,000+), their episodes played as HLE8 plays them. Evaluated
on the first 50 objects of the probes' development set and of the four evaluation sets (pooled over the four), each
delay beside HLE8 itself. Writes ``second_lookup.json`` beside this file.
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
from estimate_ensemble import SETS, pooled_headroom, set_headroom  # noqa: E402
from eval.tune import env_timing, evaluate  # noqa: E402
from hold_oracle import ENV, constant  # noqa: E402

ROOT = HERE.parents[3]
POLICY = ROOT / "runs" / "hle8_s0" / "policy.json"


def played_traces(seeds: list[int], first: np.ndarray, holds: list, steps: list, chunk: int = 4096) -> np.ndarray:
    """(n, steps, obs) observations of each object played with its approach action until ``steps[o]`` and ``holds[o]``
    from then on (the approach throughout where ``steps[o]`` is None); one batched env per ``chunk``."""
    spec = gym.spec(ENV)
    out = []
    for lo in range(0, len(seeds), chunk):
        sl = slice(lo, lo + chunk)
        n = len(seeds[sl])
        a1 = np.asarray(first[sl], np.float32)
        a2 = np.array([a1[i] if holds[lo + i] is None else holds[lo + i] for i in range(n)], np.float32)
        at = np.array([spec.max_episode_steps if steps[lo + i] is None else steps[lo + i] for i in range(n)])
        venv = gym.make_vec(ENV, num_envs=n, vectorization_mode="vector_entry_point")
        obs, _ = venv.reset(seed=[int(s) for s in seeds[sl]])
        trace = [obs]
        for t in range(spec.max_episode_steps - 1):
            obs, *_ = venv.step(np.where((t >= at)[:, None], a2, a1))
            trace.append(obs)
        venv.close()
        out.append(np.stack(trace, axis=1))
    return np.concatenate(out)


def hle8_play(d: dict, table: tuple, seeds: list[int], first: np.ndarray, period: float, fpa: float):
    """HLE8 on ``seeds``: (approach-only traces, switch steps, first-window features, holds, played traces)."""
    trace = hl.constant_action_traces(seeds, first) if len(seeds) <= 4096 else np.concatenate(
        [hl.constant_action_traces(seeds[i:i + 4096], first[i:i + 4096]) for i in range(0, len(seeds), 4096)])
    thr, w = d["detector"]["threshold"], d["window"]
    steps = [hl.policy_step(trace[o], thr, w) for o in range(len(seeds))]
    feats, holds = [], []
    for o, s in enumerate(steps):
        if s is None:
            feats.append(None)
            holds.append(None)
            continue
        q = hl.window_features(trace[o], s - 1 - w, w, period, fpa)
        feats.append(q)
        holds.append(hl.lookup_hold(table, hl.mlp_predict(d["mlp"], q)[0], d["k"], d["rule"]))
    del trace
    return steps, feats, holds, played_traces(seeds, first, holds, steps)


def second_features(played: np.ndarray, s: int, q1: np.ndarray, delay: int, window: int, period: float,
                    fpa: float, c: int) -> np.ndarray | None:
    """The first window's features ``q1`` and those of the ``window`` observations ending at ``s + delay`` (their
    squeeze stiffness against the detection's observation ``c``); None if the episode is too short."""
    end = s + delay
    if end >= played.shape[0]:
        return None
    lo = end - window
    squeeze = [v for j in range(lo + 1, end + 1) for v in hl.squeeze_stiffness(played, c, j, fpa)]
    return np.r_[q1, played[lo + 1:end + 1, hl.ENTRIES].ravel(), squeeze]


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--delays", type=int, nargs="+", default=[30, 60], help="[steps] after the switch")
    p.add_argument("--window", type=int, default=20)
    p.add_argument("--estimator-objects", type=int, default=14336)
    p.add_argument("--seed", type=int, default=0, help="the second MLP's torch seed")
    p.add_argument("--out", default="second_lookup.json")
    args = p.parse_args(argv)
    t0 = time.time()
    period, _ = env_timing(ENV)
    fpa = float(gym.make(ENV).unwrapped.params.force_per_amp)
    d = hl.load_fitted(POLICY)
    table = hl.table_arrays(d)
    w = d["window"]
    _, t_seeds, t_first, _ = hl.training_objects([ROOT / f for f in d["training"]["files"]])
    e_seeds = list(range(hl.ESTIMATOR_SEED, hl.ESTIMATOR_SEED + args.estimator_objects))
    seeds = list(t_seeds) + e_seeds
    first = np.vstack([t_first, hl.approach_actions(e_seeds)])
    steps, feats, _, played = hle8_play(d, table, seeds, first, period, fpa)
    labels = hl.object_parameters(seeds)
    mlps = {}
    for delay in args.delays:
        xs, used = [], []
        for o, s in enumerate(steps):
            if s is not None:
                q = second_features(played[o], s, feats[o], delay, args.window, period, fpa, s - 1 - w)
                if q is not None:
                    xs.append(q)
                    used.append(o)
        mlps[delay] = hl.fit_mlp(np.array(xs), labels[used], args.seed)
        print("delay", delay, "samples", len(used), "loss", mlps[delay]["final_loss"], round(time.time() - t0),
              flush=True)
    del played
    out, pooled = {"args": vars(args)}, {}
    for base in (12_600_000, *SETS):
        sd = list(range(base, base + 50))
        f1 = hl.approach_actions(sd)
        st, q1, h1, pl = hle8_play(d, table, sd, f1, period, fpa)
        rows = {"HLE8": []} | {f"second look-up {D} ms after the switch": [] for D in args.delays}
        for o, s in enumerate(st):
            for name in rows:
                rows[name].append((constant(f1[o]) if s is None else hl.hold_schedule(f1[o], h1[o], s, period), sd[o]))
            if s is None:
                continue
            for D in args.delays:
                q = second_features(pl[o], s, q1[o], D, args.window, period, fpa, s - 1 - w)
                if q is None:
                    continue
                h2 = hl.lookup_hold(table, hl.mlp_predict(mlps[D], q)[0], d["k"], d["rule"])
                a0 = [float(v) for v in f1[o]]
                rows[f"second look-up {D} ms after the switch"][-1] = (
                    {"kind": "phases", "actions": [a0, [float(v) for v in h1[o]], [float(v) for v in h2]],
                     "switch_times": [s * period, (s + D) * period]}, sd[o])
        names = list(rows)
        res = evaluate(ENV, [r for n in names for r in rows[n]], chunk=2048)
        comps = {n: [m["composite"] for m in res[i * 50:(i + 1) * 50]] for i, n in enumerate(names)}
        out[str(base)] = set_headroom(base, comps, pooled)
        print(base, out[str(base)], round(time.time() - t0), flush=True)
    out["pooled over the four evaluation sets"] = pooled_headroom(pooled)
    out["wall_s"] = round(time.time() - t0)
    (HERE / args.out).write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
