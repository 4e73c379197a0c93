"""Tune the best constant action of an env on its training distribution (the ``tuned`` fixed-gain baseline).

    python -m eval.tune --env impedance_envs/GripperGrasp-v0 --objects 24 --popsize 10 --generations 20

CMA-ES (``cma``, fixed ``--seed``) over the env's default action box [-1, 1]^n, minimizing the mean composite
score (the env record's ``composite``, :class:`impedance_envs.registry.EnvRecord`) over the training objects:
reset seeds ``--first-seed`` .. ``--first-seed + --objects - 1`` (the training range; held-out evaluation uses
seeds 5,000,000+). The start point is the analog baseline's action (the zero action of the gripper's residual mode, the
paper's fixed H on the RCC), so the result is never worse than the baseline on these objects. Writes
``impedance_envs/baselines/tuned/<EnvName>.json`` (read by :class:`impedance_envs.baselines.TunedFixedBaseline`):
the action, its training score, the analog score on the same objects, the command, seed, budget, objects and
wall time.

The rollouts of a batch of (schedule, seed) rows are shared with :mod:`eval.oracle` (:func:`evaluate`): the
gripper envs step all rows in one batched env (:class:`~impedance_envs.gripper.envs.base.GripperVectorEnv`), other
envs loop over one env. A schedule is ``{"kind": "constant", "action": [...]}`` or ``{"kind": "two_phase",
"action1": [...], "action2": [...], "switch_time": s}`` (action1 for the steps that start before ``switch_time``),
``{"kind": "phases", "actions": [a0, a1, ...], "switch_times": [t1, ...]}`` (the same with several switches: action
``a_j`` from ``t_j`` on, the times non-decreasing, one fewer than the actions) or, on the supervised gripper envs,
``{"kind": "contact", "action1": [...], "action2": [...]}``: action1 until the close-to-force supervisor has found
the object (both fingers stopped on it, the state ``CS.HAS_WIDTH`` of
:func:`impedance_envs.gripper.control.close_to_force_step`: a signal the controller itself computes from the
measured positions and velocities), action2 from the next step on -- a two-phase schedule switched by the device's
own contact detection instead of by the clock.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401  (registers the ids)
from eval.compare import composite_score
from impedance_envs._cli import UsageError, at_least, output_dir, run_cli
from impedance_envs.baselines.tuned import TUNED_DIR
from impedance_envs.registry import ENVS, record

# --- schedules -----------------------------------------------------------------------------------------


#: Schedule kinds (module docstring).
KINDS = ("constant", "two_phase", "phases", "contact")
#: ``switch_step`` of a contact-switched schedule: no clock switch (its switch is the supervisor's)
NEVER = 2**62


def _check_kind(schedule: dict) -> str:
    kind = schedule.get("kind")
    if kind not in KINDS:
        raise ValueError(f"schedule kind must be one of {KINDS}, got {kind!r}")
    return kind


def _time_step(t: float, period: float) -> int:
    """Index of the first step that starts at or after time ``t`` (steps k with k * period < t come before)."""
    return int(math.ceil(t / period - 1e-9))


def switch_step(schedule: dict, period: float) -> int:
    """Index of the first step that uses action2 (steps k with k * period < switch_time use action1)."""
    kind = _check_kind(schedule)
    if kind == "constant":
        return 0
    if kind == "contact":
        return NEVER
    if kind == "phases":
        raise ValueError("a 'phases' schedule has several switches: use phases()")
    return _time_step(schedule["switch_time"], period)


def phases(schedule: dict, period: float) -> tuple[list, list[int]]:
    """(actions, switch steps) of a clock schedule: action ``j`` from switch step ``j - 1`` on (one step fewer than
    actions). A ``contact`` schedule's second action has no clock step (:data:`NEVER`)."""
    kind = _check_kind(schedule)
    if kind == "constant":
        return [schedule["action"]], []
    if kind != "phases":
        return [schedule["action1"], schedule["action2"]], [switch_step(schedule, period)]
    actions, times = schedule["actions"], list(schedule["switch_times"])
    if len(actions) != len(times) + 1 or any(b < a for a, b in zip(times, times[1:], strict=False)):
        raise ValueError(f"a 'phases' schedule needs one more action than switch_times and non-decreasing times; "
                         f"got {len(actions)} actions and switch_times {times}")
    return list(actions), [_time_step(t, period) for t in times]


def schedule_action(schedule: dict, step: int, period: float, contact: bool = False) -> np.ndarray:
    """The schedule's action at ``step``; ``contact``: the supervisor has found the object before this step
    (used by the ``contact`` kind only)."""
    if _check_kind(schedule) == "contact":
        return np.asarray(schedule["action2" if contact else "action1"], dtype=np.float32)
    actions, steps = phases(schedule, period)
    return np.asarray(actions[sum(step >= k for k in steps)], dtype=np.float32)


def supervisor_found(core) -> np.ndarray:
    """Per row of a gripper core: has the close-to-force supervisor found the object (``CS.HAS_WIDTH``)?"""
    from impedance_envs.gripper.layout import CS

    return core.SS[:, CS.HAS_WIDTH] > 0.0


def analog_action(env_id: str) -> np.ndarray:
    """The analog baseline's action as a constant: the zero action (gripper, residual mode) or the paper's
    fixed H (RCC)."""
    env = gym.make(env_id)
    try:
        if env_id.startswith("impedance_envs/Rcc"):
            from impedance_envs.baselines import RccFixedHBaseline
            return np.asarray(RccFixedHBaseline(env).predict(np.zeros(env.observation_space.shape))[0], float)
        if getattr(env.unwrapped.core, "action_mode", "residual") != "residual":
            raise ValueError("the analog baseline is a constant action only in the residual action mode")
        return np.zeros(env.action_space.shape, dtype=float)
    finally:
        env.close()


# --- rollouts ------------------------------------------------------------------------------------------


def _is_gripper(env_id: str) -> bool:
    return env_id.startswith("impedance_envs/Gripper")


def _evaluate_gripper(env_id: str, rows: list[tuple[dict, int]], env_kwargs: dict, options: list) -> list[dict]:
    spec = gym.spec(env_id)
    cls = gym.envs.registration.load_env_creator(spec.vector_entry_point)
    n = len(rows)
    venv = cls(num_envs=n, max_episode_steps=spec.max_episode_steps, **env_kwargs)
    period = venv.core.period
    seeds = [seed for _, seed in rows]
    venv.reset(seed=seeds)
    for i, opts in enumerate(options):
        if opts:  # the same seed with this row's reset options (other rows are not reset again)
            venv.reset(seed=seeds, options={"reset_mask": np.arange(n) == i, **opts})
    n_act = venv.core.n_act
    # per row its phases' actions (float32 as a policy hands them to the single env: eval.compare replays these
    # schedules bit for bit) and switch steps, padded with the last action and NEVER to the longest schedule's
    plan = [phases(s, period) for s, _ in rows]
    n_ph = max(len(a) for a, _ in plan)
    acts = np.array([a + [a[-1]] * (n_ph - len(a)) for a, _ in plan], dtype=np.float32).reshape(n, n_ph, n_act)
    ks = np.array([k + [NEVER] * (n_ph - 1 - len(k)) for _, k in plan], dtype=np.int64).reshape(n, n_ph - 1)
    by_contact = np.array([s["kind"] == "contact" for s, _ in rows])
    found = np.zeros(n, dtype=bool)  # contact rows: the supervisor found the object before this step
    returns = np.zeros(n)
    done = np.zeros(n, dtype=bool)
    out: list[dict | None] = [None] * n
    step = 0
    while not done.all():
        phase = np.where(found, 1, (step >= ks).sum(axis=1))  # a contact row's second phase: its supervisor's
        act = acts[np.arange(n), phase]
        _, rew, term, trunc, info = venv.step(act)
        live = ~done
        returns[live] += rew[live]
        ended = np.flatnonzero(live & (term | trunc))
        for i in ended:
            out[i] = {key: float(v[i]) for key, v in info["metrics"].items()}
            out[i]["return"] = float(returns[i])
            out[i]["episode_steps"] = step + 1
        done[ended] = True
        if by_contact.any():
            found |= by_contact & supervisor_found(venv.core)
        step += 1
    venv.close()
    return out


def _evaluate_single(env_id: str, rows: list[tuple[dict, int]], env_kwargs: dict, options: list) -> list[dict]:
    env = gym.make(env_id, **env_kwargs)
    period = float(getattr(env.unwrapped, "dt", 1.0))
    out = []
    for (schedule, seed), opts in zip(rows, options, strict=True):
        if _check_kind(schedule) == "contact":
            raise ValueError(f"schedule kind 'contact' needs a gripper env's close-to-force supervisor; {env_id} has "
                             "none")
        env.reset(seed=seed, options=opts)
        ret, step = 0.0, 0
        while True:
            _, r, term, trunc, info = env.step(schedule_action(schedule, step, period))
            ret += float(r)
            step += 1
            if term or trunc:
                break
        m = {key: float(v) for key, v in info["metrics"].items()}
        m["return"], m["episode_steps"] = ret, step
        out.append(m)
    env.close()
    return out


def evaluate(env_id: str, rows: list[tuple[dict, int]], env_kwargs: dict | None = None,
             options: list | None = None, chunk: int = 512) -> list[dict]:
    """Metrics (plus ``return``, ``episode_steps`` and ``composite``) of each (schedule, reset seed) row, reset
    with ``options[i]`` where given (as eval.compare resets its fixed objects)."""
    env_kwargs = dict(env_kwargs or {})
    options = list(options) if options is not None else [None] * len(rows)
    out = []
    for i in range(0, len(rows), chunk):
        part = rows[i:i + chunk]
        out += (_evaluate_gripper if _is_gripper(env_id) else _evaluate_single)(env_id, part, env_kwargs,
                                                                                options[i:i + chunk])
    for m in out:
        m["composite"] = composite_score(env_id, m)
    return out


def env_timing(env_id: str, env_kwargs: dict | None = None) -> tuple[float, float]:
    """(seconds per step, seconds of a full episode) of the env."""
    env = gym.make(env_id, **(env_kwargs or {}))
    u = env.unwrapped
    period = float(u.core.period if hasattr(u, "core") else u.dt)
    duration = float(env.spec.max_episode_steps) * period
    env.close()
    return period, duration


# --- search --------------------------------------------------------------------------------------------


#: What ``cma`` is given for our seed 0: cma seeds its generator from the clock for 0 (and None), which made a
#: search with ``--seed 0`` unrepeatable. Every other seed is passed through, so runs with seeds > 0 repeat as
#: they did.
CMA_SEED_FOR_ZERO = 2**31 - 1


def cma_seed(seed: int) -> int:
    """The ``seed`` option for ``cma`` that makes our ``seed`` repeatable (:data:`CMA_SEED_FOR_ZERO`)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    return int(seed) if seed > 0 else CMA_SEED_FOR_ZERO


def cma_search(objective, x0, sigma0: float, popsize: int, generations: int, seed: int):
    """Minimize ``objective(list of x) -> list of scores`` with CMA-ES in [-1, 1]^n; returns (best x, best score,
    evaluations). ``x0`` itself is evaluated first, so the result is never worse than it."""
    import cma

    x0 = np.clip(np.asarray(x0, dtype=float), -1, 1)
    best_x, best_f = x0, float(objective([x0])[0])
    evals = 1
    es = cma.CMAEvolutionStrategy(x0, sigma0, {"seed": cma_seed(seed), "popsize": popsize, "bounds": [-1, 1],
                                               "verbose": -9, "maxiter": generations})
    for _ in range(generations):
        xs = es.ask()
        fs = [float(f) for f in objective(xs)]
        evals += len(xs)
        es.tell(xs, fs)
        i = int(np.argmin(fs))
        if fs[i] < best_f:
            best_x, best_f = np.asarray(xs[i], float), fs[i]
    return np.clip(best_x, -1, 1), best_f, evals


def tune(env_id: str, objects: int, first_seed: int, popsize: int, generations: int, seed: int,
         sigma0: float = 0.3) -> dict:
    seeds = list(range(first_seed, first_seed + objects))
    x0 = analog_action(env_id)
    t0 = time.time()

    def objective(xs):
        rows = [({"kind": "constant", "action": list(map(float, x))}, s) for x in xs for s in seeds]
        scores = np.array([m["composite"] for m in evaluate(env_id, rows)]).reshape(len(xs), len(seeds))
        return scores.mean(axis=1)

    best_x, best_f, evals = cma_search(objective, x0, sigma0, popsize, generations, seed)
    wall = time.time() - t0
    analog = evaluate(env_id, [({"kind": "constant", "action": list(map(float, x0))}, s) for s in seeds])
    tuned = evaluate(env_id, [({"kind": "constant", "action": list(map(float, best_x))}, s) for s in seeds])
    env = gym.make(env_id)
    names = list(getattr(getattr(env.unwrapped, "core", None), "action_names", ["H_n", "H_t", "corner"]))
    env.close()
    return {
        "env": env_id, "action": [float(v) for v in best_x], "action_names": names,
        "env_kwargs": {}, "composite": record(env_id).composite[0],
        "training_score": float(best_f), "analog_training_score": float(np.mean([m["composite"] for m in analog])),
        "training_success": float(np.mean([m.get("success", 0.0) for m in tuned])),
        "analog_training_success": float(np.mean([m.get("success", 0.0) for m in analog])),
        "seeds": [seeds[0], seeds[-1]], "search": {"method": "CMA-ES (cma)", "seed": seed, "popsize": popsize,
                                                   "generations": generations, "sigma0": sigma0,
                                                   "evaluations": evals, "episodes": evals * len(seeds)},
        "wall_time_s": round(wall, 1), "command": "python -m eval.tune " + " ".join(sys.argv[1:]),
        "git_commit": _git_commit(),
    }


def _git_commit() -> str | None:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                              cwd=Path(__file__).resolve().parents[1]).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def tuned_path(env_id: str) -> Path:
    return TUNED_DIR / (env_id.split("/")[-1] + ".json")


@dataclass
class Args:
    """Tune the best constant action of an env on its training distribution (the tuned fixed-gain baseline)."""

    env: str
    """registered id (impedance_envs/...)"""
    objects: Annotated[int, at_least(1)] = 24
    """training objects: reset seeds first-seed.."""
    first_seed: Annotated[int, at_least(0)] = 0
    """first training reset seed"""
    popsize: Annotated[int, at_least(2)] = 10
    """CMA-ES population"""
    generations: Annotated[int, at_least(1)] = 20
    """CMA-ES generations"""
    seed: Annotated[int, at_least(0)] = 0
    """CMA-ES seed"""
    out: str | None = None
    """output JSON (None: impedance_envs/baselines/tuned/<EnvName>.json)"""


def run(a: Args) -> None:
    r = record(a.env)
    if r is None or r.composite is None:
        raise UsageError(f"--env {a.env}: no composite score for it; known: "
                         f"{sorted(e.id for e in ENVS if e.composite)}")
    if a.first_seed + a.objects > 5_000_000:
        raise UsageError("--first-seed/--objects: training seeds must stay below 5,000,000 (held-out evaluation seeds)")
    out = Path(a.out) if a.out else tuned_path(a.env)
    output_dir(out.parent, "--out")
    result = tune(a.env, a.objects, a.first_seed, a.popsize, a.generations, a.seed)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: result[k] for k in ("action", "training_score", "analog_training_score",
                                             "training_success", "wall_time_s")}))
    print(f"wrote {out}")


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, run, argv, description=__doc__)


if __name__ == "__main__":
    main()
