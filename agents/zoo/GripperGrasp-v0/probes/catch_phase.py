"""Probe: a "catch" phase between the detection and the identified hold -- one residual for every object.

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/catch_phase.py   # ~40 s
    (after command_hlr5.txt for seed 0: runs/hlr5_s0/policy.json, whose detector and window it uses)

The identify-then-hold policies keep the approach's gains for the window's 20 steps after the detection, while the
first-impact peak lies a median 6 ms after the touch-down (``impact_rise.py``). Could a gain vector applied from
the detection on, the same residual for every object (the approach's action plus a searched delta, clipped to the
box), take some of the first impact before the hold? On the first 128 training objects the policy holds
(``hold_oracle_train2048_policystep.json``), three phases by the clock of each object's own approach episode: the
approach until its detection step, approach + delta until the policy's switch (detection + window), then the
object's OWN hold searched at that switch (privileged: the best case for the hold). CMA-ES over the delta (popsize
8, 12 generations, sigma 0.2, from 0 = no catch). Writes ``catch_phase.json`` beside this file.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import cma
import gymnasium as gym
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import impedance_envs  # noqa: E402,F401  (registers the ids)
from agents import hold_lookup as hl  # noqa: E402
from eval.compare import composite_score  # noqa: E402
from hold_oracle import ENV  # noqa: E402

POLICY = HERE.parents[3] / "runs" / "hlr5_s0" / "policy.json"
N_OBJECTS, GENERATIONS = 128, 12


def main() -> None:
    if not POLICY.is_file():
        raise SystemExit(f"{POLICY}: missing; run command_hlr5.txt for seed 0 first")
    d = hl.load_fitted(POLICY)
    objs = [o for o in json.loads((HERE / "hold_oracle_train2048_policystep.json").read_text())["objects"]
            if o.get("policy_step") is not None][:N_OBJECTS]
    seeds = [o["seed"] for o in objs]
    a1 = np.array([o["schedule"]["action1"] for o in objs], dtype=np.float32)
    a3 = np.array([o["schedule"]["action2"] for o in objs], dtype=np.float32)
    k2 = np.array([o["policy_step"] for o in objs])
    k1 = k2 - d["window"]  # the detection's observation: the policy's first step that could act on it
    spec = gym.spec(ENV)
    cls = gym.envs.registration.load_env_creator(spec.vector_entry_point)

    def mean_composite(deltas) -> np.ndarray:
        n_c = len(deltas)
        n = len(seeds) * n_c
        venv = cls(num_envs=n, max_episode_steps=spec.max_episode_steps)
        venv.reset(seed=seeds * n_c)
        first, hold = np.tile(a1, (n_c, 1)), np.tile(a3, (n_c, 1))
        catch = np.clip(np.concatenate([a1 + np.asarray(x, np.float32) for x in deltas]), -1, 1)
        s1, s2 = np.tile(k1, n_c), np.tile(k2, n_c)
        done, out, step = np.zeros(n, bool), np.zeros(n), 0
        while not done.all():
            act = np.where((step >= s2)[:, None], hold, np.where((step >= s1)[:, None], catch, first))
            _, _, term, trunc, info = venv.step(act)
            for i in np.flatnonzero(~done & (term | trunc)):
                out[i] = composite_score(ENV, {k: float(v[i]) for k, v in info["metrics"].items()})
                done[i] = True
            step += 1
        venv.close()
        return out.reshape(n_c, len(seeds)).mean(axis=1)

    t0 = time.time()
    base = float(mean_composite([np.zeros(5)])[0])
    es = cma.CMAEvolutionStrategy(np.zeros(5), 0.2, {"seed": 1, "popsize": 8, "bounds": [-2, 2], "verbose": -9})
    best, history = (base, np.zeros(5)), []
    for _ in range(GENERATIONS):
        xs = es.ask()
        sc = mean_composite(xs)
        es.tell(xs, sc.tolist())
        j = int(np.argmin(sc))
        if sc[j] < best[0]:
            best = (float(sc[j]), np.asarray(xs[j]))
        history.append(round(float(sc.min()), 4))
    out = {"objects": len(seeds), "no_catch": round(base, 4), "best_catch": round(best[0], 4),
           "best_delta": [round(float(v), 4) for v in best[1]], "generation_best": history,
           "seconds": round(time.time() - t0, 1)}
    (HERE / "catch_phase.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
