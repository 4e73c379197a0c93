"""Training objects of recipe LSRF256 (zoo README): the first 256 training-range reset seeds on which LSR256's
latch fires.

LSR256's policy (``action_offset`` tuned, a linear map without bias of one feature: the running peak of the
load-ratio estimate |i1 + i2| Km / F_target through ``observation_peak``, 0 up to an estimate of 5, rising to 5
at 6 and capped there) plays tuned's action exactly
while that feature is 0, whatever its weights: until the feature leaves 0 the episode is tuned's. So the objects
on which it ever leaves 0 under tuned are exactly the objects on which some weights change anything; on every
other object all candidates score the same. This probe plays tuned (residual 0) through the recipe's wrappers
on reset seeds 500,000,000 + k (inside train.ars's training range [10^8, 10^9), used by no evaluation) and keeps
the first 256 seeds whose feature leaves 0.

Run from the checkout (``train`` is not installed with the package, hence the path):
``PYTHONPATH=. NUMBA_NUM_THREADS=1 python agents/zoo/GripperTransport-v0/probes/firing_objects.py`` (under a
minute); writes ``firing_objects.json`` (the seeds, for ``--hp fixed_objects=...``) and prints the
table of the README.
"""

import json
import pathlib

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401  (registers the ids)
from train.envs import make_vec_env

ID = "impedance_envs/GripperTransport-v0"
HERE = pathlib.Path(__file__).parent
BASE, BATCH, WANT = 500_000_000, 256, 256
#: LSR256's policy input (command_lsr256.txt), without the objective's metric_hinge terms (no effect on actions)
WRAPPERS = [{"action_offset": {"action": "tuned"}},
            {"observation_peak": {"sums": [["ia1", "ia2"]], "scale": [0.0908], "over": ["target_force"],
                                  "above": [25.0], "clip": [5.0]}},
            {"observation_subset": {"keep": [20]}}]
BINS = [(0, 0.5), (0.5, 1), (1, 2), (2, 4), (4, np.inf)]

venv = make_vec_env(ID, BATCH, 0, None, WRAPPERS, "batched")
fired, candidates = [], 0
while len(fired) < WANT:
    seeds = list(range(BASE + candidates, BASE + candidates + BATCH))
    venv.seed(seeds)
    obs = venv.reset()
    peak, running = obs[:, 0].copy(), np.ones(BATCH, bool)
    while running.any():  # each env's first episode (the batch ends together: one episode length)
        obs, _, done, infos = venv.step(np.zeros((BATCH, 5), np.float32))
        last = np.array([i["terminal_observation"][0] if d else o[0] for o, d, i in zip(obs, done, infos,
                                                                                         strict=True)])
        peak = np.where(running, np.maximum(peak, last), peak)
        running &= ~done
    fired += [s for s, p in zip(seeds, peak, strict=True) if p > 0]
    candidates += BATCH
fired = fired[:WANT]
(HERE / "firing_objects.json").write_text(json.dumps(fired) + "\n")

single = gym.make(ID).unwrapped
rho_all, rho_fired = [], []
for s in range(BASE, BASE + candidates):
    single.reset(seed=s)
    ep = single.episode
    rho = ep["ball"].mass * ep["acceleration"] / ep["target_force"]
    rho_all.append(rho)
    if s in fired:
        rho_fired.append(rho)
rho_all, rho_fired = np.array(rho_all), np.array(rho_fired)
print(f"seeds {BASE:,} .. {BASE + candidates - 1:,}: {candidates} candidates, the latch fires under tuned on "
      f"{len(fired)} of the first {fired[-1] - BASE + 1} (kept: {fired[0]:,} .. {fired[-1]:,})")
print("| m*alpha/F_target | candidates | of which fire (first 256 kept) |\n|---|---|---|")
for lo, hi in BINS:
    n_all = int(((rho_all >= lo) & (rho_all < hi))[: fired[-1] - BASE + 1].sum())
    n_fired = int(((rho_fired >= lo) & (rho_fired < hi)).sum())
    print(f"| [{lo}, {hi}) | {n_all} | {n_fired} |")
