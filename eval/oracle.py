"""Privileged per-object oracle: the best constant and two-phase schedules searched on each object itself.

    python -m eval.oracle --env impedance_envs/GripperGrasp-v0 --seed 5000000 --n-objects 40 \\
        --out reports/oracle/GripperGrasp-v0_heldout.json

For every object (reset seed ``--seed + k``, or ``--objects``: a JSON list of reset options, seeds as
eval.compare gives them) CMA-ES (``cma``, seeded) minimizes that object's composite score
(the env record's ``composite`` in :mod:`impedance_envs.registry`) by evaluating the candidates on the very
object -- knowledge no deployable policy has, so its numbers bound what a constant or two-phase gain schedule can reach.
The oracle knows the object, not the future sensor noise: where the env's episodes carry noise apart from the
object (GripperPosition-v0; the env's ``sensor_noise``), each candidate is scored on ``--noise-replicas``
(:data:`NOISY_REPLICAS`, 16) other noise realizations of the object (reset option ``noise_seed``) and the chosen
schedule is then reported on the object's own episode, which the search never saw. (Searched on the episode
itself, the GripperPosition oracle fitted that episode's noise: on 200 objects 7,200,000+ its constant schedules
beat tuned by 0.64 in composite on their own episodes and by 0.13-0.17 on the same objects under two other noise
realizations. On 4 realizations, the default until 2026-12-25, it still chose schedules at the edge of the
success's chatter bound: on the 20 training targets of ``eval/reports/GripperPosition-v0`` 3 of the 20 own episodes
failed (chatter 20.6-29.1 /s against 20 /s) with schedules that had passed 3-4 of the 4 (11-16 of 16, those 4
among them); on 16, 20 of 20 succeed.)

* ``constant``: one action for the whole episode; start point the shipped tuned action (``eval.tune``), and the
  analog and tuned actions are candidates too (never worse than either on that object);
* ``two_phase``: (action1, action2, switch time) -- action1 for the steps that start before the switch time,
  searched over ``--switch-range`` (fractions of the episode); start point (best constant, best constant, mid);
  the best constant schedule is a candidate (two-phase is never worse than constant).

All objects are searched in lockstep, so one batched rollout evaluates every object's population
(:func:`eval.tune.evaluate`); each object's CMA-ES draws from a generator of its own (seeded by ``--search-seed``
plus the object's index), so an object's result does not depend on the objects searched beside it. The JSON (per
object: seed, options, schedule, composite, metrics; meta: budget, wall time, command) is what ``eval.compare
--policies oracle oracle_constant --oracle <file>`` replays, with the headroom captured = (analog - policy) /
(analog - oracle) in its report.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np

from eval.tune import _git_commit, analog_action, cma_seed, env_timing, evaluate
from impedance_envs._cli import UsageError, at_least, blame, output_dir, run_cli


#: most noise replicas per object (their noise seeds are ``seed * MAX_REPLICAS + k``)
MAX_REPLICAS = 64
#: noise replicas per object by default on an env with sensor noise (module docstring: on 4 the chosen schedules
#: still failed 3 of 20 training targets' own episodes by their chatter count)
NOISY_REPLICAS = 16


def replica_options(seed: int, options: dict | None, replicas: int) -> list[dict | None]:
    """The reset options an object is searched on: itself (``replicas`` 0), or ``replicas`` copies under noise
    seeds ``seed * MAX_REPLICAS + k`` (the gripper envs' ``noise_seed`` option: the same object, other sensor
    noise), never the evaluated episode's own noise."""
    if replicas == 0:
        return [options]
    return [{**(options or {}), "noise_seed": int(seed) * MAX_REPLICAS + k} for k in range(replicas)]


def _normal(seed: int):
    """``cma``'s ``randn(lam, N)`` drawn from a generator of its own (:func:`lockstep_cma`)."""
    rng = np.random.default_rng(seed)
    return lambda *shape: rng.standard_normal(shape)


def lockstep_cma(seeds: list[int], x0s: list[np.ndarray], decode, env_id: str, popsize: int, generations: int,
                 seed: int, sigma0: float, options_list=None, extra: list[list[np.ndarray]] | None = None,
                 replicas: int = 0):
    """One CMA-ES per object, all evaluated in shared batches; a candidate's score is its composite on the
    object's :func:`replica_options` (their mean). ``decode`` maps a search point to a schedule: one callable for
    every object, or a list of one per object (a schedule with per-object parts, e.g. a fixed first phase).
    Returns per object (best x, its score, its metrics: of the object's own episode where ``replicas`` > 0, else
    of the one it was scored on)."""
    import cma

    n = len(seeds)
    decoders = list(decode) if isinstance(decode, (list, tuple)) else [decode] * n
    if len(decoders) != n:
        raise ValueError(f"decode: {len(decoders)} decoders for {n} objects")
    best = [None] * n
    options_list = options_list or [None] * n
    search = [replica_options(seeds[o], options_list[o], replicas) for o in range(n)]

    def run(xs_per_object):
        rows, index, opts = [], [], []
        for o, xs in enumerate(xs_per_object):
            for j, x in enumerate(xs):
                for r in search[o]:
                    rows.append((decoders[o](x), seeds[o]))
                    index.append((o, j))
                    opts.append(r)
        ms = evaluate(env_id, rows, options=opts)
        per = [[[] for _ in xs] for xs in xs_per_object]
        for (o, j), m in zip(index, ms, strict=True):
            per[o][j].append(m)
        scores = [[float(np.mean([m["composite"] for m in mj])) for mj in po] for po in per]
        for o, xs in enumerate(xs_per_object):
            for j, x in enumerate(xs):
                if best[o] is None or scores[o][j] < best[o][1]:
                    best[o] = (np.asarray(x, float), scores[o][j], per[o][j][0])
        return scores

    start = [[x0s[o]] + (extra[o] if extra else []) for o in range(n)]
    run(start)
    # each object's own normal generator: cma's ``seed`` option seeds numpy's GLOBAL generator, which every
    # object's ``ask`` then drew from in turn, so an object's search depended on the objects searched beside it
    # (the same object's two-phase composite 3.91 in a 50-object run, 11.37 in a 200-object one)
    es = [cma.CMAEvolutionStrategy(np.clip(x0s[o], -1, 1), sigma0,
                                   {"randn": _normal(cma_seed(seed + o)), "popsize": popsize, "bounds": [-1, 1],
                                    "verbose": -9})
          for o in range(n)]
    for _ in range(generations):
        xs = [e.ask() for e in es]
        scores = run(xs)
        for o, e in enumerate(es):
            e.tell(xs[o], scores[o])
    if replicas:  # the found schedules on the objects' own episodes (never searched on)
        own = evaluate(env_id, [(decoders[o](b[0]), s) for o, (b, s) in enumerate(zip(best, seeds, strict=True))],
                       options=options_list)
        best = [(b[0], b[1], m) for b, m in zip(best, own, strict=True)]
    return best


def default_replicas(env_id: str) -> int:
    """:data:`NOISY_REPLICAS` noise replicas per object where the env's episodes carry sensor noise apart from the
    object (its ``sensor_noise``), else 0 (a noiseless episode is the object itself)."""
    import gymnasium as gym

    env = gym.make(env_id)
    noisy = bool(getattr(env.unwrapped, "sensor_noise", False))
    env.close()
    return NOISY_REPLICAS if noisy else 0


def oracle(env_id: str, seeds: list[int], options_list: list | None, popsize: int, generations: int,
           generations_two_phase: int, seed: int, switch_range: tuple[float, float], sigma0: float = 0.3,
           replicas: int | None = None) -> dict:
    from impedance_envs.baselines.tuned import tuned_values

    replicas = default_replicas(env_id) if replicas is None else replicas
    if not 0 <= replicas <= MAX_REPLICAS:
        raise ValueError(f"replicas must be in [0, {MAX_REPLICAS}], got {replicas!r}")
    period, duration = env_timing(env_id)
    analog = analog_action(env_id)
    try:
        tuned = np.asarray(tuned_values(env_id)["action"], float)
    except ValueError:
        tuned = analog
    n_act = analog.size
    lo, hi = switch_range

    def const(x):
        return {"kind": "constant", "action": [float(v) for v in np.clip(x, -1, 1)]}

    def two(x):
        x = np.clip(np.asarray(x, float), -1, 1)
        t = (lo + 0.5 * (x[-1] + 1.0) * (hi - lo)) * duration
        return {"kind": "two_phase", "action1": [float(v) for v in x[:n_act]],
                "action2": [float(v) for v in x[n_act:2 * n_act]], "switch_time": float(round(t / period) * period)}

    n = len(seeds)
    t0 = time.time()
    best_c = lockstep_cma(seeds, [tuned] * n, const, env_id, popsize, generations, seed, sigma0, options_list,
                          extra=[[analog]] * n, replicas=replicas)
    t1 = time.time()
    x0 = [np.r_[b[0], b[0], 0.0] for b in best_c]
    best_t = lockstep_cma(seeds, x0, two, env_id, popsize, generations_two_phase, seed + 10_000, sigma0,
                          options_list, replicas=replicas)
    t2 = time.time()
    objects = []
    for o in range(n):
        (xc, sc, mc), (xt, st, mt) = best_c[o], best_t[o]
        constant = {"schedule": const(xc), "composite": mc["composite"], "metrics": mc}
        two_phase = {"schedule": two(xt), "composite": mt["composite"], "metrics": mt}
        if replicas:
            constant["search_composite"], two_phase["search_composite"] = sc, st
        if sc <= st:  # the constant schedule as a two-phase one (chosen by the search's scores)
            two_phase = dict(constant)
        objects.append({"seed": int(seeds[o]), "options": (options_list or [None] * n)[o],
                        "constant": constant, "two_phase": two_phase})
    summary = {kind: {"composite": float(np.mean([ob[kind]["composite"] for ob in objects])),
                      "success": float(np.mean([ob[kind]["metrics"].get("success", 0.0) for ob in objects]))}
               for kind in ("constant", "two_phase")}
    per_candidate = max(1, replicas)
    return {"env": env_id, "env_kwargs": {}, "objects": objects, "summary": summary,
            "search": {"method": "CMA-ES per object (cma)", "seed": seed, "popsize": popsize,
                       "generations_constant": generations, "generations_two_phase": generations_two_phase,
                       "sigma0": sigma0, "switch_range_fraction": list(switch_range),
                       "noise_replicas": replicas,
                       "episodes": int(n * per_candidate * ((2 + popsize * generations)
                                                            + (1 + popsize * generations_two_phase))
                                       + (2 * n if replicas else 0))},
            "wall_time_s": {"constant": round(t1 - t0, 1), "two_phase": round(t2 - t1, 1)},
            "command": "python -m eval.oracle " + " ".join(sys.argv[1:]), "git_commit": _git_commit()}


@dataclass
class Args:
    """Privileged per-object oracle: the best constant and two-phase schedules searched on each object itself."""

    env: str
    """registered id (impedance_envs/...)"""
    out: str
    """output JSON"""
    seed: Annotated[int, at_least(0)] = 5_000_000
    """first reset seed (5,000,000: held out)"""
    n_objects: Annotated[int, at_least(1)] = 20
    """objects (seeds seed..seed+n-1)"""
    objects: str | None = None
    """JSON list of reset options (seed + k for object k)"""
    popsize: Annotated[int, at_least(2)] = 8
    """CMA-ES population per object"""
    generations: Annotated[int, at_least(1)] = 12
    """generations of the constant search"""
    generations_two_phase: Annotated[int, at_least(1)] = 16
    """generations of the two-phase search"""
    search_seed: Annotated[int, at_least(0)] = 0
    """CMA-ES seed (object k: seed + k)"""
    switch_range: tuple[float, float] = (0.02, 0.8)
    """switch time range as fractions of the episode: LOW HIGH"""
    noise_replicas: Annotated[int, at_least(0)] | None = None
    """search each object on this many other sensor-noise realizations of it (default: 16 where the env has
    sensor noise, else 0 = the object's own episode)"""


def run(a: Args) -> None:
    lo, hi = a.switch_range
    if not 0.0 < lo < hi < 1.0:
        raise UsageError(f"--switch-range: expected 0 < low < high < 1, got {lo} {hi}")
    options_list = None
    n = a.n_objects
    if a.objects:
        from eval.compare import load_objects

        options_list = load_objects(a.objects)
        n = len(options_list)
    seeds = list(range(a.seed, a.seed + n))
    out = Path(a.out)
    output_dir(out.parent, "--out")
    with blame("--env"):
        if a.noise_replicas is not None and a.noise_replicas > MAX_REPLICAS:
            raise UsageError(f"--noise-replicas: at most {MAX_REPLICAS}, got {a.noise_replicas}")
        result = oracle(a.env, seeds, options_list, a.popsize, a.generations, a.generations_two_phase, a.search_seed,
                        (lo, hi), replicas=a.noise_replicas)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({"summary": result["summary"], "wall_time_s": result["wall_time_s"]}))
    print(f"wrote {out}")


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, run, argv, description=__doc__)


if __name__ == "__main__":
    main()
