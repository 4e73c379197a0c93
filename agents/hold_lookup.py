"""GripperGrasp-v0: a policy that identifies the object after the touch-down and holds it with looked-up gains.

    python -m agents.hold_lookup agents/zoo/GripperGrasp-v0/probes/hold_oracle_train2048.json --seed 0 \\
        --out runs/hold_lookup_s0/policy.json                 # fit (seconds); then
    python -m eval.compare --env impedance_envs/GripperGrasp-v0 --policies tuned runs/hold_lookup_s0/policy.json ...

The approach is an existing agent's (``approach_model``, e.g. the zoo's recipe LB384G1: a gain vector chosen by the
target force), played through its own wrappers. From step ``DETECT_FROM`` on, the touch-down is detected from the
observations: the first observation whose measured currents |I1| + |I2| (observation units) exceed ``threshold``
(above the approach's own largest value). The ``window`` observations from the detection on are turned into
features (:func:`window_features`: the raw sensor entries, a squeeze stiffness per observation, the target force,
the detection time), a small MLP estimates the object's centred parameters (log stiffness, radius, target force)
from them, and the hold action -- applied from the next step to the episode's end -- is chosen among the ``k``
nearest training objects in those parameters by the ``rule``: ``mean``, the mean of their hold actions (recipe
HL2048); ``robust``, the one of their hold actions with the least mean composite over those ``k`` objects
(:func:`robust_choice`; recipe HLR5); ``wide``, the same among their hold actions and those of every training object
in their cost-table rows. The composites are read from a cost table made at fit time (:func:`cost_table`: each
training object played with each of its ``m`` nearest training objects' hold actions, switched where the policy
switches). The table's hold actions are the hold oracle's (``agents/zoo/GripperGrasp-v0/probes/hold_oracle.py``: a
constant hold per training object, searched on that very object; ``probes/policy_step_holds.py``: the same with the
switch at the policy's step); the MLP is fitted on the training objects' true parameters, and with
``--estimator-objects N`` on N more objects' (reset seeds 30,000,000 on: an approach episode each, no hold search).
With ``--second-delay D`` (recipe HLS60) the hold is looked up once more, D steps after the switch, for a second MLP's
estimate from the first window's features and those of the ``--second-window`` observations ending then (the
second finger's touch shows the radius the first window confuses with the ball's position; the MLP is fitted on the
same objects, played as the policy plays them, :func:`second_samples`). Nothing privileged is used at play time: the
policy sees the env's observations only. The probes that led here: the zoo README, "What it takes to get there"
and "Probe: a second look-up".

The fitted policy is one JSON file (``kind: hold_lookup``): what :class:`HoldLookupPolicy` plays and
``eval.compare --policies <file>`` loads.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import gymnasium as gym
import numpy as np
import tyro

from impedance_envs._cli import UsageError, at_least, blame, run_cli

ENV = "impedance_envs/GripperGrasp-v0"
REPO = Path(__file__).resolve().parents[1]
KIND, FORMAT = "hold_lookup", 1
#: the sensor entries of the window features: positions, velocity and acceleration estimates, currents, voltages,
#: commands (the GripperGrasp observation table)
ENTRIES = list(range(12))
TARGET_ENTRY = 18
OBS_POSITION_SCALE, OBS_CURRENT_SCALE = 0.03175, 8.0  # the Grasp observation's scales [m], [A]
#: detections start here (the approach's first steps move the fingers with large currents)
DETECT_FROM = 20
#: the hold rules (module docstring) and those of them that read a cost table
RULES, COST_RULES = ("mean", "robust", "wide"), ("robust", "wide")
#: the approach the hold-oracle training files were searched after: recipe LB384G1 seed 0 (the zoo's model.zip)
APPROACH_MODEL = "agents/zoo/GripperGrasp-v0/report/models/s0/final.zip"
#: the first reset seed of the estimator-only objects (``fit``'s ``estimator_objects``; never used elsewhere)
ESTIMATOR_SEED = 30_000_000


#: the centred parameters of a sampled object, in :func:`object_features`' columns
FEATURE_NAMES = ("(log10 k - 4)/2", "log10 p / 2", "(log10 m + 0.65)/0.65", "(radius - 1.5 cm)/1 cm",
                 "(target - 11 N)/9 N")
#: the columns of :func:`object_features` the MLP estimates and the lookup keys on (log10 k, radius, target force)
PARAMETER_COLUMNS = [0, 3, 4]


def object_features(seeds: list[int]) -> np.ndarray:
    """Each reset seed's sampled object as centred parameters (FEATURE_NAMES; privileged: known at fit time only)."""
    env = gym.make(ENV)
    out = []
    for s in seeds:
        env.reset(seed=int(s))
        ep = env.unwrapped.episode
        b = ep["ball"]
        out.append([(math.log10(b.stiffness) - 4) / 2, math.log10(b.damping) / 2, (math.log10(b.mass) + 0.65) / 0.65,
                    (b.radius - 0.015) / 0.01, (ep["target_force"] - 11.0) / 9.0])
    env.close()
    return np.array(out)


def object_parameters(seeds: list[int]) -> np.ndarray:
    """The training labels: each reset seed's centred (log10 stiffness, radius, target force)."""
    return object_features(seeds)[:, PARAMETER_COLUMNS]


def approach_actions(seeds: list[int]) -> np.ndarray:
    """(n, 5) float32: the approach model's env action on each reset seed's object, from the reset observation
    through its wrappers (as :class:`HoldLookupPolicy` applies it; constant over the approach: the model reads the
    target force only, the hold-oracle files' ``action1``)."""
    from agents.policies import load_agent
    from agents.wrappers import ActionOffset

    agent = load_agent(REPO / APPROACH_MODEL)
    env = agent.make_env()
    w = env
    while not isinstance(w, ActionOffset):
        w = w.env
    out = []
    for s in seeds:
        obs, _ = env.reset(seed=int(s))
        act, _ = agent.predict(obs, deterministic=True)
        out.append(w.action(np.clip(act, w.action_space.low, w.action_space.high)))
    env.close()
    return np.array(out, dtype=np.float32)


def constant_action_traces(seeds: list[int], actions: np.ndarray) -> np.ndarray:
    """(n, steps, obs) observations of episodes with a constant action per object (one batched env; the reset's
    observation first)."""
    spec = gym.spec(ENV)
    venv = gym.make_vec(ENV, num_envs=len(seeds), vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=[int(s) for s in seeds])
    trace = [obs]
    for _ in range(spec.max_episode_steps - 1):
        obs, *_ = venv.step(actions)
        trace.append(obs)
    venv.close()
    return np.stack(trace, axis=1)


def squeeze_stiffness(obs: np.ndarray, c: int, j: int, force_per_amp: float) -> tuple[float, float]:
    """(log10 F, log10 F/dx) at observation ``j`` of the trace ``obs``: F the mean of the two measured armature
    currents times Km/rg (the static grip force, Sec. II), dx half the closing of the measured finger width since
    observation ``c`` -- a squeeze stiffness in N/m."""
    width0 = (obs[c, 1] - obs[c, 0]) * OBS_POSITION_SCALE
    width = (obs[j, 1] - obs[j, 0]) * OBS_POSITION_SCALE
    force = max(force_per_amp * 0.5 * (abs(obs[j, 6]) + abs(obs[j, 7])) * OBS_CURRENT_SCALE, 1e-3)
    dx = max(0.5 * (width0 - width), 1e-6)
    return math.log10(force), math.log10(force / dx)


def window_features(obs: np.ndarray, c: int | None, w: int, period: float, force_per_amp: float) -> np.ndarray | None:
    """Features of the ``w`` observations after ``c`` (observation indices c+1 .. c+w of the trace ``obs``): their
    sensor entries (ENTRIES), the squeeze stiffness of each against observation ``c``, the target force and c's
    time. None if ``c`` is None or the trace is too short."""
    if c is None or c + w >= obs.shape[0]:
        return None
    squeeze = [v for j in range(c + 1, c + 1 + w) for v in squeeze_stiffness(obs, c, j, force_per_amp)]
    return np.r_[obs[c + 1:c + 1 + w, ENTRIES].ravel(), squeeze, obs[0, TARGET_ENTRY], c * period]


def detected_step(obs: np.ndarray, threshold: float) -> int | None:
    """The detection on a whole trace, as :class:`HoldLookupPolicy` makes it step by step: the observation index
    j >= DETECT_FROM of the first |I1| + |I2| above ``threshold``, returned as j - 1 (the step in which the
    contact showed; the window's features start at observation j)."""
    s = np.abs(obs[:, 6]) + np.abs(obs[:, 7])
    hit = np.flatnonzero(s[DETECT_FROM:] > threshold)
    return int(DETECT_FROM + hit[0] - 1) if hit.size else None


def policy_step(obs: np.ndarray, threshold: float, window: int) -> int | None:
    """The step from which :class:`HoldLookupPolicy` holds on the trace ``obs`` (the detection's observation plus
    the window, :func:`detected_step` + 1 + ``window``); None if it never holds (no detection, or too late)."""
    c = detected_step(obs, threshold)
    return None if c is None or c + 1 + window >= obs.shape[0] else c + 1 + window


def played_traces(seeds: list[int], first: np.ndarray, holds: list, steps: list) -> np.ndarray:
    """(n, steps, obs) observations of each object played with its approach action ``first[o]`` until step
    ``steps[o]`` and ``holds[o]`` from then on (the approach throughout where ``steps[o]`` is None; one batched env,
    as :func:`constant_action_traces`)."""
    spec = gym.spec(ENV)
    n = len(seeds)
    a1 = np.asarray(first, np.float32)
    a2 = np.array([a1[i] if steps[i] is None else holds[i] for i in range(n)], np.float32)
    at = np.array([spec.max_episode_steps if steps[i] is None else steps[i] for i in range(n)])
    venv = gym.make_vec(ENV, num_envs=n, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=[int(s) for s in seeds])
    trace = [obs]
    for t in range(spec.max_episode_steps - 1):
        obs, *_ = venv.step(np.where((t >= at)[:, None], a2, a1))
        trace.append(obs)
    venv.close()
    return np.stack(trace, axis=1)


def second_features(obs: np.ndarray, s: int, q1: np.ndarray, delay: int, window: int, force_per_amp: float,
                    c: int) -> np.ndarray | None:
    """Features of the second look-up ``delay`` steps after the switch ``s``: the first window's ``q1`` and the
    sensor entries of the ``window`` observations ending at index s + delay of the trace ``obs``, with their squeeze
    stiffness against the detection's observation ``c``. None if the trace is too short."""
    end = s + delay
    if end >= obs.shape[0]:
        return None
    squeeze = [v for j in range(end - window + 1, end + 1) for v in squeeze_stiffness(obs, c, j, force_per_amp)]
    return np.r_[q1, obs[end - window + 1:end + 1, ENTRIES].ravel(), squeeze]


def hold_schedule(approach, hold, step: int, period: float) -> dict:
    """The ``eval.tune`` schedule the policy plays on an object: ``approach`` until ``step``, ``hold`` from it on."""
    return {"kind": "two_phase", "action1": [float(v) for v in approach], "action2": [float(v) for v in hold],
            "switch_time": float(step * period)}


def played_schedule(approach, hold, step: int | None, period: float) -> dict:
    """:func:`hold_schedule`, or the approach throughout where ``step`` is None (the policy never holds the object)."""
    if step is None:
        return {"kind": "constant", "action": [float(v) for v in approach]}
    return hold_schedule(approach, hold, step, period)


def cost_table(seeds: list[int], approach: np.ndarray, holds: np.ndarray, keys: np.ndarray, steps: list, m: int,
               period: float) -> tuple[np.ndarray, np.ndarray]:
    """(neighbours, costs) of the ``robust`` and ``wide`` rules: per training object ``i`` its ``m`` nearest
    training objects in ``keys`` (Euclidean, itself first) and the composite of object ``i`` played with its
    approach action until ``steps[i]`` and object ``neighbours[i, r]``'s hold action from then on (NaN where
    ``steps[i]`` is None: the policy never holds it). Both (n, m); one batched env (``eval.tune.evaluate``)."""
    from eval.tune import evaluate

    dist = np.linalg.norm(keys[:, None, :] - keys[None, :, :], axis=2)
    nbr = np.argsort(dist, axis=1, kind="stable")[:, :m]
    rows, where = [], []
    for i, s in enumerate(seeds):
        if steps[i] is None:
            continue
        for r in range(m):
            rows.append((hold_schedule(approach[i], holds[nbr[i, r]], steps[i], period), int(s)))
            where.append((i, r))
    cost = np.full(nbr.shape, np.nan)
    for (i, r), mtr in zip(where, evaluate(ENV, rows, chunk=2048), strict=True):
        cost[i, r] = mtr["composite"]
    return nbr, cost


def robust_choice(near: np.ndarray, nbr: np.ndarray, cost: np.ndarray, wide: bool = False) -> int:
    """The training object among the candidates whose hold action has the least mean cost over the objects of
    ``near`` (nearest first) whose row of the cost table holds it (ties: the earlier candidate). Rule ``robust``:
    the candidates are ``near`` itself and need a cost on at least half of them; rule ``wide`` (``wide``): also
    every other training object in their rows (in index order), and a candidate needs a cost on all of them. The
    nearest one if none qualifies."""
    near = [int(j) for j in near]
    rows = [{int(j): r for r, j in enumerate(nbr[i])} for i in near]
    candidates = near + (sorted({int(j) for i in near for j in nbr[i]} - set(near)) if wide else [])
    best, best_j = np.inf, near[0]
    for j in candidates:
        vals = [cost[i, row[j]] for i, row in zip(near, rows, strict=True) if j in row and np.isfinite(cost[i, row[j]])]
        enough = len(vals) == len(near) if wide else 2 * len(vals) >= len(near)
        if enough and np.mean(vals) < best:
            best, best_j = float(np.mean(vals)), j
    return best_j


def fit_mlp(x: np.ndarray, y: np.ndarray, seed: int, hidden: int = 64, epochs: int = 2000) -> dict:
    """A small MLP (two tanh layers of ``hidden``; torch, Adam lr 1e-3, weight decay 1e-4, full batch, ``epochs``,
    seeded) from standardized features ``x`` to standardized targets ``y``; returned as plain lists (the JSON)."""
    import torch

    torch.manual_seed(seed)
    mu, sd = x.mean(axis=0), x.std(axis=0) + 1e-9
    ym, ys = y.mean(axis=0), y.std(axis=0) + 1e-9
    xt = torch.tensor((x - mu) / sd, dtype=torch.float32)
    yt = torch.tensor((y - ym) / ys, dtype=torch.float32)
    net = torch.nn.Sequential(torch.nn.Linear(x.shape[1], hidden), torch.nn.Tanh(), torch.nn.Linear(hidden, hidden),
                              torch.nn.Tanh(), torch.nn.Linear(hidden, y.shape[1]))
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, weight_decay=1e-4)
    for _ in range(epochs):
        opt.zero_grad()
        loss = ((net(xt) - yt) ** 2).mean()
        loss.backward()
        opt.step()
    layers = [m for m in net if isinstance(m, torch.nn.Linear)]
    return {"x_mean": mu.tolist(), "x_std": sd.tolist(), "y_mean": ym.tolist(), "y_std": ys.tolist(),
            "layers": [{"weight": m.weight.detach().double().numpy().tolist(),
                        "bias": m.bias.detach().double().numpy().tolist()} for m in layers],
            "hidden": hidden, "epochs": epochs, "seed": seed, "final_loss": float(loss.item())}


def mlp_predict(m: dict, q: np.ndarray) -> np.ndarray:
    """The MLP of :func:`fit_mlp` on features ``q`` (float64, tanh between the layers)."""
    z = (np.atleast_2d(q) - np.asarray(m["x_mean"])) / np.asarray(m["x_std"])
    layers = m["layers"]
    for i, layer in enumerate(layers):
        z = z @ np.asarray(layer["weight"]).T + np.asarray(layer["bias"])
        if i < len(layers) - 1:
            z = np.tanh(z)
    return z * np.asarray(m["y_std"]) + np.asarray(m["y_mean"])


def table_arrays(d: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """A fitted policy's table as arrays: (keys, holds, neighbours, costs); the last two None without a cost table
    (rule ``mean``), the costs' JSON nulls (never held) as NaN."""
    t = d["table"]
    if "costs" not in t:
        return np.asarray(t["keys"]), np.asarray(t["holds"]), None, None
    return (np.asarray(t["keys"]), np.asarray(t["holds"]), np.asarray(t["neighbours"]),
            np.array(t["costs"], dtype=float))


def lookup_hold(table: tuple, est: np.ndarray, k: int, rule: str) -> np.ndarray:
    """The hold action (float64) the ``rule`` takes from a fitted policy's ``table`` (:func:`table_arrays`) for the
    estimated parameters ``est``: ``mean``, the mean of the k nearest training objects' holds; ``robust`` /
    ``wide``, :func:`robust_choice` among the k nearest (stable order). What :class:`HoldLookupPolicy` plays and the
    probes replay."""
    keys, holds, nbr, cost = table
    dist = np.linalg.norm(keys - est, axis=1)
    if rule in COST_RULES:
        near = np.argsort(dist, kind="stable")[:k]
        return holds[robust_choice(near, nbr, cost, wide=rule == "wide")]
    return holds[np.argsort(dist)[:k]].mean(axis=0)


class HoldLookupPolicy:
    """Plays a fitted ``hold_lookup`` JSON (module docstring) with SB3's ``predict`` signature, for one env (an
    observation of shape (20,) or (1, 20)); its state is the episode's observation history, reset by
    :meth:`begin_episode` or an ``episode_start``."""

    def __init__(self, path: str | Path):
        from agents.policies import load_agent
        from agents.wrappers import ActionOffset

        self.path = Path(path)
        d = load_fitted(self.path)
        self.d = d
        approach = Path(d["approach_model"])
        if not approach.is_absolute() and not approach.exists():
            approach = REPO / approach  # a path from the checkout's root, as fit writes it
        self.approach = load_agent(approach)
        env = self.approach.make_env()
        chain = []
        while isinstance(env, gym.Wrapper):
            chain.append(env)
            env = env.env
        self._env = env
        # the approach's observation transforms, inner first: gymnasium's ObservationWrapper.observation, or the
        # package's stateful wrappers' _observe (ObservationPeak); the replay is tested against the agent's own run
        self._obs_wrappers = [w for w in reversed(chain)
                              if isinstance(w, gym.ObservationWrapper) or hasattr(w, "_observe")]
        offsets = [w for w in chain if isinstance(w, ActionOffset)]
        self._offset = offsets[0] if offsets else None
        self._space = chain[0].action_space if chain else env.action_space
        self.period = float(env.unwrapped.core.period)
        self.force_per_amp = float(env.unwrapped.params.force_per_amp)
        self.table = table_arrays(d)  # (keys, holds, neighbours, costs)
        self.rule = d.get("rule", "mean")  # the files of recipe HL2048 have no rule field: the mean
        self.begin_episode(None, None)

    def begin_episode(self, seed, options) -> None:
        self.history, self.detected, self.hold, self.switch, self.q1 = [], None, None, None, None
        for w in self._obs_wrappers:
            if hasattr(w, "_peak"):
                w._peak = None  # ObservationPeak's running peak restarts at a reset

    def _approach_action(self, obs: np.ndarray) -> np.ndarray:
        o = obs
        for w in self._obs_wrappers:
            o = w.observation(o) if isinstance(w, gym.ObservationWrapper) else w._observe(o)
        a, _ = self.approach.predict(o, deterministic=True)
        a = np.clip(a, self._space.low, self._space.high)
        return self._offset.action(a) if self._offset is not None else a

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if episode_start is not None and bool(np.asarray(episode_start).ravel()[0]) and self.history:
            self.begin_episode(None, None)
        obs = np.asarray(observation, dtype=np.float32)
        if obs.ndim > 1 and obs.shape[0] != 1:
            raise ValueError(f"HoldLookupPolicy plays one env: got observations of shape {obs.shape}")
        obs = obs.ravel()
        self.history.append(obs)
        t = len(self.history) - 1  # this observation's index in the episode (the reset's is 0)
        d = self.d
        # the approach until the hold is chosen (its wrappers' running state is then never read again)
        approach = self._approach_action(obs) if self.hold is None else None
        if self.detected is None and t >= DETECT_FROM and abs(obs[6]) + abs(obs[7]) > d["detector"]["threshold"]:
            self.detected = t
        w = d["window"]
        if self.hold is None and self.detected is not None and t == self.detected + w:
            trace = np.stack(self.history)
            q = window_features(trace, self.detected - 1, w, self.period, self.force_per_amp)
            est = mlp_predict(d["mlp"], q)[0]
            self.hold = lookup_hold(self.table, est, d["k"], self.rule).astype(np.float32)
            self.switch, self.q1 = t, q
        second = d.get("second")
        if second is not None and self.switch is not None and t == self.switch + second["delay"]:
            q2 = second_features(np.stack(self.history), self.switch, self.q1, second["delay"], second["window"],
                                 self.force_per_amp, self.detected - 1)
            self.hold = lookup_hold(self.table, mlp_predict(second["mlp"], q2)[0], d["k"], self.rule).astype(np.float32)
        return (self.hold if self.hold is not None else approach), state


def load_fitted(path: Path) -> dict:
    """A fitted policy's JSON, checked: a clear error naming the file and the field."""
    try:
        d = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable JSON ({exc})") from None
    if not isinstance(d, dict) or d.get("kind") != KIND:
        raise ValueError(f"{path}: kind must be {KIND!r}, got {d.get('kind') if isinstance(d, dict) else d!r}")
    if d.get("format") != FORMAT:
        raise ValueError(f"{path}: format must be {FORMAT}, got {d.get('format')!r}")
    for key in ("env", "approach_model", "detector", "window", "k", "mlp", "table"):
        if key not in d:
            raise ValueError(f"{path}: missing field {key!r}")
    if d["env"] != ENV:
        raise ValueError(f"{path}: env must be {ENV}, got {d['env']!r}")
    keys, holds = np.asarray(d["table"].get("keys")), np.asarray(d["table"].get("holds"))
    if keys.ndim != 2 or holds.ndim != 2 or len(keys) != len(holds) or len(keys) < d["k"]:
        raise ValueError(f"{path}: table.keys and table.holds must be two lists of equal length >= k")
    rule = d.get("rule", "mean")
    if rule not in RULES:
        raise ValueError(f"{path}: rule must be one of {RULES}, got {rule!r}")
    if rule in COST_RULES:
        for key in ("neighbours", "costs"):
            a = np.asarray(d["table"].get(key), dtype=float)
            if a.ndim != 2 or a.shape[0] != len(keys):
                raise ValueError(f"{path}: table.{key} must be a list of one row per table entry (rule {rule!r})")
    second = d.get("second")
    if second is not None:
        for key in ("delay", "window"):
            v = second.get(key) if isinstance(second, dict) else None
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{path}: second.{key} must be an integer >= 1, got {v!r}")
        if second["window"] > second["delay"] + d["window"]:
            raise ValueError(f"{path}: second.window ({second['window']}) must be <= second.delay + window "
                             f"({second['delay'] + d['window']}): it would reach before the detection")
        if "mlp" not in second:
            raise ValueError(f"{path}: missing field 'second.mlp'")
    return d


def training_objects(files: list[Path]) -> tuple[list[dict], list[int], np.ndarray, np.ndarray]:
    """The hold-oracle training files' objects with a hold (schedule kind ``two_phase``; several files joined): the
    objects, their reset seeds, approach actions (float32, as a policy hands them to the env) and hold actions."""
    objs = [o for f in files for o in json.loads(Path(f).read_text())["objects"]
            if o["schedule"]["kind"] == "two_phase"]
    if len({o["seed"] for o in objs}) != len(objs):
        raise ValueError(f"training files {[str(f) for f in files]}: a reset seed appears twice")
    return (objs, [o["seed"] for o in objs], np.array([o["schedule"]["action1"] for o in objs], dtype=np.float32),
            np.array([o["schedule"]["action2"] for o in objs]))


def trace_samples(trace: np.ndarray, threshold: float, window: int, period: float,
                  force_per_amp: float) -> tuple[list[np.ndarray], list[int]]:
    """(window features, their traces' indices) of the traces on which the detector fires early enough."""
    xs, used = [], []
    for o in range(len(trace)):
        q = window_features(trace[o], detected_step(trace[o], threshold), window, period, force_per_amp)
        if q is not None:
            xs.append(q)
            used.append(o)
    return xs, used


def mlp_samples(seeds: list[int], actions: np.ndarray, threshold: float, window: int, period: float,
                force_per_amp: float, chunk: int = 4096) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """(window features, true parameters, indices into ``seeds``) of the objects the detector finds early enough,
    each played with its approach action (one batched env per ``chunk`` of objects, to bound the traces' memory)."""
    xs, used = [], []
    for lo in range(0, len(seeds), chunk):
        x, u = trace_samples(constant_action_traces(seeds[lo:lo + chunk], actions[lo:lo + chunk]), threshold, window,
                             period, force_per_amp)
        xs += x
        used += [lo + o for o in u]
    return np.array(xs), object_parameters([seeds[o] for o in used]), used


def first_stage(policy: dict, seeds: list[int], actions: np.ndarray, period: float,
                force_per_amp: float) -> tuple[list, list, list]:
    """``policy``'s first stage (a fitted JSON) on ``seeds``, their approach actions ``actions``: (switch steps, the
    first window's features, the holds; None where it never holds). One batched env: the approach episodes."""
    thr, w = policy["detector"]["threshold"], policy["window"]
    table = table_arrays(policy)
    trace = constant_action_traces(seeds, actions)
    steps = [policy_step(trace[o], thr, w) for o in range(len(seeds))]
    q1 = [None if s is None else window_features(trace[o], s - 1 - w, w, period, force_per_amp)
          for o, s in enumerate(steps)]
    holds = [None if q is None else lookup_hold(table, mlp_predict(policy["mlp"], q)[0], policy["k"],
                                                policy.get("rule", "mean")) for q in q1]
    return steps, q1, holds


def first_stage_play(policy: dict, seeds: list[int], actions: np.ndarray, period: float,
                     force_per_amp: float) -> tuple[list, list, list, np.ndarray]:
    """:func:`first_stage`, then the observations of the episodes played with its holds (a second batched env)."""
    steps, q1, holds = first_stage(policy, seeds, actions, period, force_per_amp)
    return steps, q1, holds, played_traces(seeds, actions, holds, steps)


def second_samples(seeds: list[int], actions: np.ndarray, policy: dict, delay: int, window2: int, period: float,
                   force_per_amp: float, chunk: int = 4096) -> tuple[np.ndarray, list[int]]:
    """(second look-up features, indices into ``seeds``) of the objects ``policy`` (a fitted JSON without its second
    stage) holds, each played as it plays them (:func:`first_stage_play`, per ``chunk`` of objects), the features
    ``delay`` steps after the switch (:func:`second_features`)."""
    w = policy["window"]
    xs, used = [], []
    for lo in range(0, len(seeds), chunk):
        steps, q1, _, played = first_stage_play(policy, seeds[lo:lo + chunk], actions[lo:lo + chunk], period,
                                                force_per_amp)
        for o, s in enumerate(steps):
            q = None if s is None else second_features(played[o], s, q1[o], delay, window2, force_per_amp, s - 1 - w)
            if q is not None:
                xs.append(q)
                used.append(lo + o)
    return np.array(xs), used


def fit(train_json: Path | list[Path], seed: int, window: int = 20, k: int = 5, threshold: float = 0.055,
        rule: str = "mean", m: int = 24, estimator_objects: int = 0, second_delay: int = 0,
        second_window: int = 20) -> dict:
    """Fit a ``hold_lookup`` policy on hold-oracle training files (``hold_lookup.py --train N [--first-seed F]``:
    per object its seed and the schedule, approach ``action1`` and hold ``action2``; several files are joined):
    the approach episodes replayed (one batched env), the detection and window features per object, the MLP on
    the true parameters, the table of (true parameters, hold action); for ``rule`` ``robust`` or ``wide`` the cost table
    of each object's ``m`` nearest (:func:`cost_table`; minutes). ``estimator_objects``: that many more objects (reset
    seeds ESTIMATOR_SEED on, :func:`approach_actions`) train the MLP beside the table's (an identifier needs only
    an object's approach episode and its true parameters, not its hold-oracle search). ``second_delay`` > 0: a second
    MLP, on the first window's features and those of the ``second_window`` observations ending ``second_delay`` steps
    after the switch, fitted on the same objects played as the policy plays them (:func:`second_samples`); the
    policy looks the hold up again for its estimate then (the module docstring)."""
    if rule not in RULES:
        raise ValueError(f"rule must be one of {RULES}, got {rule!r}")
    from eval.tune import env_timing

    files = [Path(train_json)] if isinstance(train_json, (str, Path)) else [Path(f) for f in train_json]
    objs, seeds, first, _ = training_objects(files)
    period, _ = env_timing(ENV)
    force_per_amp = float(gym.make(ENV).unwrapped.params.force_per_amp)
    trace = constant_action_traces(seeds, first)
    labels = object_parameters(seeds)
    xs, used = trace_samples(trace, threshold, window, period, force_per_amp)
    x, y = np.array(xs), labels[used]
    extra = {}
    if estimator_objects > 0:
        e_seeds = list(range(ESTIMATOR_SEED, ESTIMATOR_SEED + estimator_objects))
        e_first = approach_actions(e_seeds)
        xe, ye, e_used = mlp_samples(e_seeds, e_first, threshold, window, period, force_per_amp)
        x, y = np.vstack([x, xe]), np.vstack([y, ye])
        extra = {"estimator_objects": estimator_objects, "estimator_seeds": [e_seeds[0], e_seeds[-1]],
                 "estimator_samples": len(e_used)}
    mlp = fit_mlp(x, y, seed)
    holds = [o["schedule"]["action2"] for o in objs]  # as the files hold them (the JSON's table)
    table = {"keys": labels.tolist(), "holds": holds}
    if rule in COST_RULES:
        steps = [policy_step(trace[o], threshold, window) for o in range(len(seeds))]
        nbr, cost = cost_table(seeds, first, np.asarray(holds), labels, steps, m, period)
        table.update(neighbours=nbr.tolist(), costs=[[None if np.isnan(v) else float(v) for v in r] for r in cost])
    d = {"kind": KIND, "format": FORMAT, "env": ENV, "approach_model": APPROACH_MODEL,
         "detector": {"signal": "|I1| + |I2| (observation units)", "threshold": threshold, "from_step": DETECT_FROM},
         "window": window, "k": k, **({"rule": rule} if rule != "mean" else {}),  # (HL2048's files: no field)
         "parameters": [FEATURE_NAMES[c] for c in PARAMETER_COLUMNS], "mlp": mlp, "table": table,
         "training": {"files": [str(f) for f in files], "objects": len(objs), "mlp_samples": len(used),
                      "seeds": [min(seeds), max(seeds)], **extra}}
    if second_delay > 0:
        all_seeds, all_first = list(seeds), first
        if estimator_objects > 0:
            all_seeds += e_seeds
            all_first = np.vstack([first, e_first])
        x2, used2 = second_samples(all_seeds, all_first, d, second_delay, second_window, period, force_per_amp)
        labels2 = object_parameters([all_seeds[o] for o in used2])
        d["second"] = {"delay": second_delay, "window": second_window, "mlp": fit_mlp(x2, labels2, seed),
                       "samples": len(used2)}
    return d


@dataclass
class Args:
    """Fit a GripperGrasp-v0 hold_lookup policy on a hold-oracle training file."""

    train: Annotated[list[str], tyro.conf.Positional]
    """the hold oracle's training objects (hold_oracle_train<N>[_from<F>].json of the GripperGrasp probes; several
    are joined)"""
    out: str
    """the fitted policy's JSON"""
    seed: int = 0
    """the MLP's torch seed"""
    window: Annotated[int, at_least(1)] = 20
    """observations after the detection the features are taken from"""
    k: Annotated[int, at_least(1)] = 5
    """the nearest training objects the hold is chosen from (rule mean: their hold actions averaged)"""
    threshold: float = 0.055
    """the detector's current threshold (observation units)"""
    rule: Literal["mean", "robust", "wide"] = "mean"
    """how the hold is chosen among the k nearest: their mean, or the action doing best on them (module docstring)"""
    m: Annotated[int, at_least(1)] = 24
    """rules robust and wide: the neighbours per training object in the cost table"""
    estimator_objects: Annotated[int, at_least(0)] = 0
    """more objects (reset seeds 30,000,000 on) whose approach episodes train the MLP only"""
    second_delay: Annotated[int, at_least(0)] = 0
    """steps after the switch at which the hold is looked up again for a second estimate (0: never)"""
    second_window: Annotated[int, at_least(1)] = 20
    """observations ending at the second look-up its MLP adds to the first window's features"""


def run(a: Args) -> None:
    for f in a.train:
        if not Path(f).is_file():
            raise UsageError(f"train: {f}: no such file")
    if not a.threshold > 0:
        raise UsageError(f"--threshold: must be > 0, got {a.threshold!r}")
    with blame("train"):
        d = fit([Path(f) for f in a.train], a.seed, a.window, a.k, a.threshold, a.rule, a.m, a.estimator_objects,
                a.second_delay, a.second_window)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(d))
    print(f"wrote {out}: {d['training']['mlp_samples']} MLP samples, table of {len(d['table']['keys'])}, "
          f"final loss {d['mlp']['final_loss']:.4f}")


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, run, argv, description=__doc__)


if __name__ == "__main__":
    main()
