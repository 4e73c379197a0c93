"""Probe: how much of GripperGrasp-v0's headroom can a policy reach that knows the object only after touching it?

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/hold_oracle.py   # ~3 min

The issue's goal for this env is 70 % of the analog-to-oracle headroom on the composite. The oracle
(``eval.oracle``) knows each object before the episode starts; a policy knows nothing of it before the touch-down
(the Grasp observation holds the target force and the fingers' own signals). This probe bounds what a policy can
reach that is told everything about the object from the first agent step after the touch-down on -- perfect
identification at the earliest moment any reactive policy could act on it -- and before that knows the target
force only:

* approach (phase 1): the shipped agent's own action for the episode (recipe LB384G1: a function of the target
  force alone, constant in the episode), or the tuned constant (``--approach tuned``);
* hold (phase 2): a constant action searched per object on that very object (privileged, as ``eval.oracle``;
  CMA-ES, popsize 8, 16 generations, sigma 0.3, starts: the approach action itself, the tuned action and the
  object's constant-oracle action), switched on at a time also searched per object, no earlier than the first
  agent step after the step in which the first impact lies, at most 0.25 s later.

Objects: the first 50 of the shipped agent's evaluation set (reset seeds 12,600,000..12,600,049), where
``report/oracle_12600k_first50.json`` holds the oracle and ``report/oracle_subset/`` analog's composite. The
agent's per-episode action is read from the model (its wrappers applied) and checked to replay the report's rows
bit for bit. Writes ``hold_oracle_<approach>.json`` beside this file and prints the composite and the headroom.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401  (registers the ids)
from agents.policies import load_agent
from agents.wrappers import ActionOffset
from eval.oracle import lockstep_cma
from eval.tune import env_timing, evaluate
from impedance_envs.baselines.tuned import tuned_values

ENV = "impedance_envs/GripperGrasp-v0"
HERE = Path(__file__).resolve().parent
ZOO = HERE.parent
SEEDS = list(range(12_600_000, 12_600_050))
AGENT_LABEL = "grasp_lb384g1_s0/final"  # the shipped model's row label in report/
WINDOW = 0.25  # the hold's switch is searched up to this long after the earliest moment [s]


def agent_actions(seeds: list[int]) -> np.ndarray:
    """The env action the shipped agent applies in each episode (constant: it reads only the target force)."""
    agent = load_agent(ZOO / "model.zip")
    out = []
    for s in seeds:
        env = agent.make_env()
        obs, _ = env.reset(seed=s)
        act, _ = agent.predict(obs, deterministic=True)
        w = env
        while not isinstance(w, ActionOffset):
            w = w.env
        out.append(w.action(np.clip(act, w.action_space.low, w.action_space.high)))
        env.close()
    return np.array(out, dtype=np.float32)


def reference_composites() -> tuple[float, float]:
    """(analog's, the two-phase oracle's) mean composite on SEEDS: the headroom's ends (report/oracle_subset and
    the oracle JSON of the shipped agent's evaluation)."""
    report = json.loads((ZOO / "report" / "oracle_subset" / "results.json").read_text())
    oracle = json.loads((ZOO / "report" / "oracle_12600k_first50.json").read_text())
    return report["policies"]["analog"]["summary"]["composite"]["mean"], oracle["summary"]["two_phase"]["composite"]


def constant(a) -> dict:
    return {"kind": "constant", "action": [float(v) for v in a]}


def search_holds(seeds: list[int], first: np.ndarray, first_rows: list[dict], generations: int,
                 starts: list[list[np.ndarray]] | None = None):
    """Per object, the constant hold action (and its switch time, from the first agent step after the one in
    which the first contact began, up to ``WINDOW`` later) that minimizes the composite after the approach
    ``first[o]`` (whose episodes are ``first_rows``), searched on that very object (``eval.oracle.lockstep_cma``:
    popsize 8, sigma 0.3; starts the approach itself, the tuned action, and ``starts[o]``). Returns (best per
    object as lockstep_cma gives it, the earliest switch [s] per object or None if never touched, the decoders)."""
    period, _ = env_timing(ENV)
    tuned = np.array(tuned_values(ENV)["action"], dtype=np.float32)
    earliest = []  # first agent step after the one holding the first contact's start [s]; None: never touched
    for m in first_rows:
        t = m["first_impact_time"]
        earliest.append((math.floor(t / period + 1e-9) + 1) * period if m["touched"] > 0 and math.isfinite(t)
                        else None)
    n_act = tuned.size

    def decoder(o):
        a1 = [float(v) for v in first[o]]

        def decode(x):
            x = np.clip(np.asarray(x, float), -1, 1)
            if earliest[o] is None:
                return constant(a1)
            t = earliest[o] + 0.5 * (x[-1] + 1.0) * WINDOW
            return {"kind": "two_phase", "action1": a1, "action2": [float(v) for v in x[:n_act]],
                    "switch_time": float(round(t / period) * period)}
        return decode

    decoders = [decoder(o) for o in range(len(seeds))]
    x0 = [np.r_[first[o], -1.0] for o in range(len(seeds))]
    extra = [[np.r_[tuned, -1.0]] + [np.r_[a, -1.0] for a in (starts[o] if starts else [])]
             for o in range(len(seeds))]
    best = lockstep_cma(seeds, x0, decoders, ENV, 8, generations, 0, 0.3, extra=extra)
    return best, earliest, decoders


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--approach", choices=("agent", "tuned"), default="agent")
    p.add_argument("--generations", type=int, default=16)
    a = p.parse_args(argv)
    t0 = time.time()
    period, duration = env_timing(ENV)
    tuned = np.array(tuned_values(ENV)["action"], dtype=np.float32)
    report = json.loads((ZOO / "report" / "oracle_subset" / "results.json").read_text())
    oracle = json.loads((ZOO / "report" / "oracle_12600k_first50.json").read_text())
    assert [o["seed"] for o in oracle["objects"]] == SEEDS

    acts = agent_actions(SEEDS)
    agent_rows = evaluate(ENV, [(constant(x), s) for x, s in zip(acts, SEEDS, strict=True)])
    logged = report["policies"][AGENT_LABEL]["rows"]
    assert [r["seed"] for r in logged] == SEEDS
    replay = max(abs(m["composite"] - r["metrics"]["composite"]) if "composite" in r["metrics"] else
                 abs(m["first_impact_error"] - r["metrics"]["first_impact_error"])
                 for m, r in zip(agent_rows, logged, strict=True))
    print(f"agent replay: largest difference from the report's rows {replay:.3g}")

    first = acts if a.approach == "agent" else np.tile(tuned, (len(SEEDS), 1))
    first_rows = agent_rows if a.approach == "agent" else evaluate(ENV, [(constant(tuned), s) for s in SEEDS])
    starts = [[np.asarray(ob["constant"]["schedule"]["action"])] for ob in oracle["objects"]]
    best, earliest, decoders = search_holds(SEEDS, first, first_rows, a.generations, starts)
    decoder = decoders.__getitem__
    comp = {"approach only (phase 1 throughout)": float(np.mean([m["composite"] for m in first_rows])),
            "hold oracle": float(np.mean([b[2]["composite"] for b in best]))}
    analog, two_phase = reference_composites()
    headroom = {k: (analog - v) / (analog - two_phase) for k, v in comp.items()}
    by_term = {}
    for name in ("first_impact_error", "settle_time_capped", "grip_force_error", "success"):
        def val(m, name=name):
            if name == "settle_time_capped":
                return m["settle_time"] if math.isfinite(m["settle_time"]) else duration
            return float(m[name])
        by_term[name] = {"approach only": float(np.mean([val(m) for m in first_rows])),
                         "hold oracle": float(np.mean([val(b[2]) for b in best])),
                         "oracle (two-phase)": float(np.mean([val(ob["two_phase"]["metrics"])
                                                             for ob in oracle["objects"]]))}
    out = {"approach": a.approach, "seeds": [SEEDS[0], SEEDS[-1]], "composite": comp, "analog": analog,
           "oracle_two_phase": two_phase, "headroom": headroom, "by_term": by_term,
           "search": {"popsize": 8, "generations": a.generations, "sigma0": 0.3, "switch_window_s": WINDOW},
           "agent_replay_max_difference": replay, "seconds": round(time.time() - t0, 1),
           "objects": [{"seed": s, "earliest_switch_s": e, "schedule": decoder(o)(best[o][0]),
                        "composite": best[o][2]["composite"]}
                       for o, (s, e) in enumerate(zip(SEEDS, earliest, strict=True))]}
    (HERE / f"hold_oracle_{a.approach}.json").write_text(json.dumps(out, indent=1))
    print(json.dumps({k: out[k] for k in ("composite", "analog", "oracle_two_phase", "headroom", "by_term",
                                          "seconds")}, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
