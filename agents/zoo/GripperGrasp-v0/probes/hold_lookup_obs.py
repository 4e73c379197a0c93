"""Probe: the hold oracle's gains looked up from what the policy OBSERVES a few ms after the touch-down.

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/hold_lookup_obs.py   # ~1 min
    (after hold_lookup.py, whose hold_oracle_train512.json it reads)

``hold_lookup.py`` looks the hold up by the object's true parameters (privileged identification) and reaches 0.70
of the composite headroom with the mean of the 5 nearest training objects' hold-oracle actions. Here the lookup
key is the observation the policy itself has: the shipped agent's approach (LB384G1 seed 0) is played, and ``d``
agent steps after the step in which the first contact began the observation (entries 0-11: measured positions,
velocity and acceleration estimates, currents, voltages, commands; 18, 19: target force, time; standardized over
the training objects) is the key; the hold action is the mean of the 5 nearest training objects' hold-oracle
actions (``hold_oracle_train512.json``, reset seeds 0..511), applied from the next agent step on. What is still
privileged: the moment of the touch-down (the contact's first agent step, from the env's ``first_impact_time``),
which a policy would have to detect from the same signals. Scored on the hold oracle's 50 held-out objects
(12,600,000..12,600,049). Writes ``hold_lookup_obs.json`` beside this file.
"""

from __future__ import annotations

import json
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
from eval.tune import env_timing, evaluate  # noqa: E402
from hold_oracle import ENV, SEEDS, agent_actions, constant, reference_composites  # noqa: E402

KEYS = list(range(12)) + [18, 19]
DELAYS = (1, 3, 5, 10)  # agent steps after the contact's first step
K = 5


def observations(seeds: list[int], actions: np.ndarray) -> np.ndarray:
    """(n, steps, obs) observations of constant-action episodes (:func:`agents.hold_lookup.constant_action_traces`)."""
    return hl.constant_action_traces(seeds, actions)


def contact_step(rows: list[dict], period: float) -> list[int | None]:
    """The agent step (0-based) in which the first contact began; None if never touched."""
    return [math.floor(m["first_impact_time"] / period + 1e-9) if m["touched"] > 0 and
            math.isfinite(m["first_impact_time"]) else None for m in rows]


def approach_episodes(seeds: list[int], first: np.ndarray, period: float):
    """(metrics rows, observation traces, contact steps) of the approach played throughout on ``seeds``."""
    rows = evaluate(ENV, [(constant(a), s) for a, s in zip(first, seeds, strict=True)])
    return rows, observations(seeds, first), contact_step(rows, period)


def training_set(n: int = 512) -> tuple[list[dict], list[int], np.ndarray]:
    """The hold oracle's ``n`` training objects (``hold_oracle_train<n>.json``): entries, seeds, approach actions."""
    train = json.loads((HERE / f"hold_oracle_train{n}.json").read_text())["objects"]
    first = np.array([o["schedule"].get("action1", o["schedule"].get("action")) for o in train], np.float32)
    return train, [o["seed"] for o in train], first


def main() -> None:
    t0 = time.time()
    period, _ = env_timing(ENV)
    train, tr_seeds, tr_first = training_set()
    _, tr_obs, tr_c = approach_episodes(tr_seeds, tr_first, period)
    he_first = agent_actions(SEEDS)
    he_rows, he_obs, he_c = approach_episodes(SEEDS, he_first, period)
    n_steps = tr_obs.shape[1]
    analog, two_phase = reference_composites()
    out = {"approach_only": float(np.mean([m["composite"] for m in he_rows])), "k": K, "keys": KEYS, "delays": {}}
    for d in DELAYS:
        usable = [o for o, c in enumerate(tr_c) if c is not None and c + d < n_steps
                  and train[o]["schedule"]["kind"] == "two_phase"]
        key_tr = np.array([tr_obs[o, tr_c[o] + d, KEYS] for o in usable])
        mu, sd = key_tr.mean(axis=0), key_tr.std(axis=0) + 1e-9
        hold_tr = np.array([train[o]["schedule"]["action2"] for o in usable])
        scheds = []
        for o in range(len(SEEDS)):
            c = he_c[o]
            if c is None or c + d >= n_steps:
                scheds.append(constant(he_first[o]))
                continue
            key = (he_obs[o, c + d, KEYS] - mu) / sd
            near = np.argsort(np.linalg.norm((key_tr - mu) / sd - key, axis=1))[:K]
            # the observation at index c + d is the one after step c + d - 1: the hold starts at step c + d
            scheds.append({"kind": "two_phase", "action1": [float(v) for v in he_first[o]],
                           "action2": [float(v) for v in hold_tr[near].mean(axis=0)],
                           "switch_time": float((c + d) * period)})
        held = evaluate(ENV, list(zip(scheds, SEEDS, strict=True)))
        comp = float(np.mean([m["composite"] for m in held]))
        out["delays"][str(d)] = {"composite": comp, "headroom": (analog - comp) / (analog - two_phase),
                                 "success": float(np.mean([m["success"] for m in held])),
                                 "first_impact_error": float(np.mean([m["first_impact_error"] for m in held])),
                                 "grip_force_error": float(np.mean([m["grip_force_error"] for m in held]))}
    out.update({"analog": analog, "oracle_two_phase": two_phase,
                "approach_headroom": (analog - out["approach_only"]) / (analog - two_phase),
                "seconds": round(time.time() - t0, 1)})
    (HERE / "hold_lookup_obs.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
