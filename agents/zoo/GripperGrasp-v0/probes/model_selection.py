"""Probe: the hold chosen by simulating the candidates on objects that reproduce the episode so far.

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/model_selection.py   # ~7 min
    (403-440 s on an idle core; after command_hle8.txt for seed 0: runs/hle8_s0/policy.json)

HLE8's robust rule picks, among the holds of the k nearest training objects (nearest to the estimate), the one with
the least mean composite over those k training objects (the cost table). Its largest loss (~0.065 pooled) is the
transfer from neighbours to the object at hand: the neighbours differ from it in the estimate's error, in the two
parameters the estimate does not hold (damping, mass) and in the position off centre. Here the candidates are
scored instead on "particles": objects drawn around the estimate (log10 k and radius normal about the MLP's estimate,
the target force read from the observation, damping, mass and position from the env's prior), each simulated with
the episode's own approach action up to the policy's switch, and the ``--keep`` whose observations (entries 0-11,
every step from the reset to the switch) come closest to the episode's own -- the simulator as the policy's model,
the object unknown. Each candidate (the ``--candidates`` nearest training objects' holds) is played on each kept
particle from the switch on; the hold is the candidate with the least mean composite. The first 50 objects of the
probes' development set (12,600,000+) and of the four evaluation sets (12,800,000+ ... 13,100,000+); headroom against
analog and each set's committed two-phase oracle, pooled over the four; beside it HLE8's own choice and, privileged,
the best candidate on the object itself. Writes ``model_selection.json`` beside this file.
"""

from __future__ import annotations

import argparse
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
from estimate_ensemble import SETS, row_composites, set_headroom, write_output  # noqa: E402
from estimator_data import features  # noqa: E402
from eval.tune import env_timing, evaluate  # noqa: E402
from hold_oracle import ENV, constant  # noqa: E402
from impedance_envs.gripper.envs.objects import DEFAULT_RANGES  # noqa: E402
from impedance_envs.gripper.params import FULLY_OPEN  # noqa: E402

ROOT = HERE.parents[3]
POLICY = ROOT / "runs" / "hle8_s0" / "policy.json"


def particle_traces(options: list[dict], action: np.ndarray, steps: int) -> np.ndarray:
    """(n, steps + 1, obs) observations of the objects ``options`` (reset options) played with one constant
    ``action`` for ``steps`` steps (one batched env)."""
    n = len(options)
    venv = gym.make_vec(ENV, num_envs=n, vectorization_mode="vector_entry_point")
    venv.reset(seed=[0] * n)
    obs = None
    for i, opts in enumerate(options):
        obs, _ = venv.reset(seed=[0] * n, options={"reset_mask": np.arange(n) == i, **opts})
    trace = [obs]
    acts = np.repeat(np.asarray(action, np.float32)[None], n, axis=0)
    for _ in range(steps):
        obs, *_ = venv.step(acts)
        trace.append(obs)
    venv.close()
    return np.stack(trace, axis=1)


def draw_particles(rng: np.random.Generator, est: np.ndarray, target: float, n: int, sd_logk: float,
                   sd_radius: float) -> list[dict]:
    """``n`` reset options around the estimate ``est`` (centred log10 k, radius, target; hl.FEATURE_NAMES)."""
    lo_r, hi_r = DEFAULT_RANGES["radius_range"]
    out = []
    for _ in range(n):
        logk = float(np.clip(est[0] * 2 + 4 + rng.normal(0, sd_logk), 2.0, 6.0))
        r = float(np.clip(est[1] * 0.01 + 0.015 + rng.normal(0, sd_radius), lo_r, hi_r))
        damping = float(math.exp(rng.uniform(math.log(0.01), math.log(100.0))))
        mass = float(rng.uniform(*DEFAULT_RANGES["mass_range"]))
        room = FULLY_OPEN - r - 1e-3
        pos = float(np.clip(rng.uniform(*DEFAULT_RANGES["position_range"]), -room, room))
        k = 10.0 ** logk
        out.append({"ball": {"radius": r, "mass": mass, "stiffness": k, "damping": damping, "position": pos},
                    "target_force": float(min(target, 0.5 * k * r))})
    return out


#: the particles' coordinates: log10 k, radius [m], log10 damping, mass [kg], position [m]; and their bounds
def _coords(opts: dict) -> list[float]:
    b = opts["ball"]
    return [math.log10(b["stiffness"]), b["radius"], math.log10(b["damping"]), b["mass"], b["position"]]


def _options(c, target: float) -> dict:
    logk, r, logp, mass, pos = (float(v) for v in c)
    lo_r, hi_r = DEFAULT_RANGES["radius_range"]
    r = min(max(r, lo_r), hi_r)
    room = FULLY_OPEN - r - 1e-3
    k = 10.0 ** min(max(logk, 2.0), 6.0)
    return {"ball": {"radius": r, "mass": min(max(mass, 0.05), 1.0), "stiffness": k,
                     "damping": 10.0 ** min(max(logp, -2.0), 2.0), "position": min(max(pos, -room), room)},
            "target_force": float(min(target, 0.5 * k * r))}


def identify(rng, est, target, real, action, s, args) -> list[dict]:
    """The ``args.keep`` particles closest to the episode's observations ``real[:s + 1]``: a first draw around the
    estimate (:func:`draw_particles`), then ``args.rounds - 1`` rounds of the cross-entropy method (normal in
    :func:`_coords` about the elite, the best 2 x keep so far)."""
    parts = draw_particles(rng, est, target, args.particles, args.sd_logk, args.sd_radius)
    pool, dists = [], []
    for rnd in range(args.rounds):
        if rnd:
            elite = np.array([_coords(pool[i]) for i in np.argsort(dists)[:2 * args.keep]])
            mu, sd = elite.mean(axis=0), elite.std(axis=0) + np.array([0.01, 2e-4, 0.05, 0.01, 2e-4])
            parts = [_options(mu + sd * rng.normal(size=5), target) for _ in range(args.particles)]
        ptr = particle_traces(parts, action, s)
        pool += parts
        dists += list(((ptr[:, :, hl.ENTRIES] - real[None, :s + 1, hl.ENTRIES]) ** 2).sum(axis=(1, 2)))
    return [pool[i] for i in np.argsort(dists)[:args.keep]]


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--particles", type=int, default=256)
    p.add_argument("--keep", type=int, default=8)
    p.add_argument("--candidates", type=int, default=16)
    p.add_argument("--sd-logk", type=float, default=0.3, help="[decades] the particles' spread of log10 k")
    p.add_argument("--sd-radius", type=float, default=0.004, help="[m] the particles' spread of the radius")
    p.add_argument("--sets", type=int, nargs="+", default=[12_600_000, *SETS])
    p.add_argument("--n", type=int, default=50)
    p.add_argument("--rounds", type=int, default=1, help="draws of --particles (the later ones: cross-entropy)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="model_selection.json")
    args = p.parse_args(argv)
    period, _ = env_timing(ENV)
    u = gym.make(ENV).unwrapped
    force_per_amp = float(u.params.force_per_amp)
    fscale = float(u.core.task.force_scale)  # the target entry is the target force over it
    d = hl.load_fitted(POLICY)
    table = hl.table_arrays(d)
    keys, holds = table[0], table[1]
    rng = np.random.default_rng(args.seed)
    out, pooled = {"args": vars(args)}, {}
    t0 = time.time()
    for base in args.sets:
        seeds = list(range(base, base + args.n))
        first, steps, feats = features(seeds, d, period, force_per_amp)
        real = hl.constant_action_traces(seeds, first)
        rows = {"HLE8 (robust rule)": [], "model selection": [], "best candidate on the object (privileged)": []}
        for o, sd in enumerate(seeds):
            s = steps[o]
            if s is None:
                for r in rows.values():
                    r.append((constant(first[o]), sd))
                continue
            est = hl.mlp_predict(d["mlp"], feats[o])[0]
            own = hl.lookup_hold(table, est, d["k"], d["rule"])
            cand_idx = np.argsort(np.linalg.norm(keys - est, axis=1), kind="stable")[:args.candidates]
            cands = [holds[j] for j in cand_idx]
            target = float(real[o][0, hl.TARGET_ENTRY]) * fscale
            kept = identify(rng, est, target, real[o], first[o], s, args)
            a0 = [float(v) for v in first[o]]
            sched = [hl.hold_schedule(a0, c, s, period) for c in cands]
            res = evaluate(ENV, [(sc, 0) for _ in kept for sc in sched], options=[kp for kp in kept for _ in sched],
                           chunk=2048)
            cost = np.array([m["composite"] for m in res]).reshape(len(kept), len(cands)).mean(axis=0)
            pick = cands[int(np.argmin(cost))]
            true_res = evaluate(ENV, [(sc, sd) for sc in sched], chunk=2048)
            best = cands[int(np.argmin([m["composite"] for m in true_res]))]
            rows["HLE8 (robust rule)"].append((hl.hold_schedule(a0, own, s, period), sd))
            rows["model selection"].append((hl.hold_schedule(a0, pick, s, period), sd))
            rows["best candidate on the object (privileged)"].append((hl.hold_schedule(a0, best, s, period), sd))
        comps = row_composites(rows, args.n)
        if args.n == 50:
            out[str(base)] = set_headroom(base, comps, pooled)
        out[f"{base} composites"] = {n: round(float(np.mean(v)), 4) for n, v in comps.items()}
        print(base, round(time.time() - t0), out.get(str(base)), out[f"{base} composites"], flush=True)
    write_output(out, pooled, HERE / args.out, t0)


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
