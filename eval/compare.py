"""Compare saved agents with the analog baselines on one fixed set of objects, and write a report.

    python -m eval.compare --env impedance_envs/GripperGrasp-v0 \\
        --policies analog naive runs/GripperGrasp-v0_ppo_s0/best.zip --objects objects.json --out reports/grasp

Every policy meets the same objects: episode ``k`` of every policy is reset with the same seed and the same
``options`` (``--objects``: a JSON list of ``reset(options=...)`` dicts such as ``{"ball": {...},
"target_force": N}``; without it, ``--n-objects`` draws from the env's own distribution with seeds from
``--seed`` on, far from training's ``seed + i``). A policy is a baseline name (``analog``, ``naive``:
:data:`BASELINES`) or a path to an SB3 zip; the zip's VecNormalize statistics (``<stem>_vecnormalize.pkl`` or
``vecnormalize.pkl`` beside it) are frozen, and the env wrappers and kwargs it was trained with are read
from the run's ``config.yaml`` beside it. Everything acts through SB3's ``predict(obs, state, episode_start,
deterministic=True)``: baselines and agents share one scoring path.

Writes ``<out>/objects.json`` (the objects used, replayable with ``--objects``), ``<out>/results.json`` -- per policy
the mean and 95 % Student-t interval of every ``info["metrics"]`` entry, paired differences against the reference policy
(first baseline given) on the same objects, and the per-episode rows -- plus ``metrics.png`` (per-metric comparison) and
``time_response_<k>.png`` (the same object under every policy over time, paper style).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import impedance_envs  # noqa: F401  (registers the ids)
from agents.policies import find_vecnormalize, load_agent  # noqa: F401  (find_vecnormalize: re-export)
from agents.wrappers import apply_wrappers
from impedance_envs._cli import UsageError, blame, output_dir, run_cli
from impedance_envs.registry import ENVS, Composite, composite_score, composite_terms

#: env id -> baseline name -> ("module:Class", env kwargs it needs): the records' ``baselines``
#: (:class:`impedance_envs.registry.EnvRecord` says how a baseline is built).
BASELINES = {r.id: r.baselines for r in ENVS}
#: Policies read from a cached :mod:`eval.oracle` result (``--oracle``): the best two-phase schedule per object
#: (two-phase includes the constant ones) and the best constant action per object.
ORACLE_POLICIES = {"oracle": "two_phase", "oracle_constant": "constant"}
#: Time-response traces plotted when present in ``info`` (flattened ``privileged.*`` keys), per env family.
TRACE_KEYS = ("privileged.contact_force", "privileged.finger_position", "privileged.ball_position")


@dataclass
class Args:
    """Compare saved agents with the analog baselines on one fixed set of objects, and write a report."""

    env: str
    """registered Gymnasium id"""
    policies: list[str]
    """baseline names (analog, naive, tuned, oracle, ...) and/or paths to SB3 zips"""
    objects: str | None = None
    """JSON list of reset options (fixed objects); without it --n-objects are drawn by the env's sampler"""
    n_objects: int = 20
    """objects drawn by the held-out sampler without --objects"""
    episodes: int = 1
    """episodes per object (seed seed + k*episodes + e)"""
    seed: int = 2_000_000
    """first reset seed (held out: training uses 0..n_envs)"""
    env_kwargs: str = "{}"
    """YAML/JSON dict of gym.make kwargs for the baselines"""
    reference: str | None = None
    """policy the others are compared to (None: the first baseline)"""
    plot_objects: int = 1
    """time-response figures for the first N objects"""
    out: str = "reports/compare"
    """output directory"""
    oracle: str | None = None
    """eval.oracle result JSON for the policies 'oracle' and 'oracle_constant' (same seeds/objects)"""


# --- policies ----------------------------------------------------------------------------------------


def _import(path: str):
    module, _, name = path.partition(":")
    return getattr(__import__(module, fromlist=[name]), name)


def baseline_names(env_id: str) -> Mapping[str, tuple[str, Mapping]]:
    """The baselines of ``env_id`` (none for an env outside the registry)."""
    return BASELINES.get(env_id, {})


#: Env kwargs that shape only an agent's training reward (not the dynamics, the observations or the metrics):
#: an agent is evaluated without them, so its ``return`` is of the same reward as the baselines'.
TRAINING_REWARD_KWARGS = ("reward_weights",)


class TaskReward(gym.Wrapper):
    """The env's own reward, kept beneath an agent's reward-shaping wrappers (``composite_penalty``,
    ``force_band_bonus``, ...): :func:`run_episode` reports the return of this reward, so every policy of a
    report is scored by the same one."""

    last_reward = 0.0

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.last_reward = float(reward)
        return obs, reward, terminated, truncated, info


@dataclass
class PolicySpec:
    """How to build one policy and the env it acts in."""

    label: str
    kind: str  # "baseline" or "agent"
    env_kwargs: dict
    wrappers: list
    build: Any  # callable(env) -> object with predict

    def make_env(self, env_id: str) -> gym.Env:
        return apply_wrappers(TaskReward(gym.make(env_id, **self.env_kwargs)), self.wrappers)


class OraclePolicy:
    """Plays the schedule an :mod:`eval.oracle` search found for the episode's object (privileged: it was
    searched on that very object). :func:`run_episode` calls :meth:`begin_episode` with the reset seed and
    options; an object the cache does not hold is an error (the oracle must be run on the same objects)."""

    def __init__(self, env, cache: dict, kind: str):
        self.kind = kind
        self.by_key = {_object_key(o["seed"], o.get("options")): o for o in cache["objects"]}
        self.period = env_period(env)
        self.schedule, self.step = None, 0

    def begin_episode(self, seed: int, options: dict | None) -> None:
        entry = self.by_key.get(_object_key(seed, options))
        if entry is None:
            raise SystemExit(f"the oracle cache has no schedule for seed {seed} (options {options}); run eval.oracle "
                             "with the same --seed/--n-objects or --objects")
        self.schedule, self.step = entry[self.kind]["schedule"], 0
        if self.schedule.get("kind") == "contact":
            raise SystemExit("replaying a contact-switched schedule is not supported (eval.oracle writes constant "
                             "and two_phase ones)")

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        from eval.tune import schedule_action

        action = schedule_action(self.schedule, self.step, self.period)
        self.step += 1
        return action, state


def _object_key(seed: int, options: dict | None) -> str:
    return json.dumps([int(seed), options], sort_keys=True, default=_json_default)


def load_policy(spec: str, env_id: str, env_kwargs: dict, oracle: str | None = None) -> PolicySpec:
    table = baseline_names(env_id)
    if spec in ORACLE_POLICIES:
        if oracle is None:
            raise SystemExit(f"policy {spec!r} plays a cached per-object schedule: pass --oracle <eval.oracle JSON>")
        cache = json.loads(Path(oracle).read_text())
        if cache.get("env") != env_id:
            raise SystemExit(f"--oracle {oracle} was searched on {cache.get('env')}, not {env_id}")
        kind = ORACLE_POLICIES[spec]
        return PolicySpec(spec, "oracle", {**env_kwargs, **cache.get("env_kwargs", {})}, [],
                          lambda env: OraclePolicy(env, cache, kind))
    if spec in table:
        target, needs = table[spec]
        cls = _import(target)
        return PolicySpec(spec, "baseline", {**env_kwargs, **needs}, [], lambda env: cls(env))
    path = Path(spec)
    if path.suffix == ".json" and path.exists():  # a fitted agents.hold_lookup policy
        from agents.hold_lookup import HoldLookupPolicy, load_fitted

        with blame(f"--policies {spec}"):
            fitted = load_fitted(path)
        if fitted["env"] != env_id:
            raise UsageError(f"--policies {spec}: fitted for {fitted['env']}, not {env_id}")
        label = str(path.parent.name + "/" + path.stem) if path.parent.name else path.stem
        return PolicySpec(label, "agent", dict(env_kwargs), [], lambda env: HoldLookupPolicy(path))
    if path.suffix != ".zip" or not path.exists():
        raise UsageError(f"--policies {spec}: neither a baseline of {env_id} ({sorted(table)}), an SB3 zip nor a "
                         "fitted agents.hold_lookup JSON")
    with blame(f"--policies {spec}"):
        agent = load_agent(path)
    if agent.env_id is not None and agent.env_id != env_id:
        raise UsageError(f"--policies {spec}: trained on {agent.env_id}, not {env_id}")
    label = str(path.parent.name + "/" + path.stem) if path.parent.name else path.stem
    # the task's reward weights (--env-kwargs' or the env's defaults), not the agent's training ones
    kwargs = {k: v for k, v in agent.env_kwargs.items() if k not in TRAINING_REWARD_KWARGS}
    kwargs.update({k: env_kwargs[k] for k in TRAINING_REWARD_KWARGS if k in env_kwargs})
    return PolicySpec(label, "agent", kwargs, agent.wrappers, lambda env: agent)


# --- episodes ----------------------------------------------------------------------------------------


def env_period(env: gym.Env) -> float:
    """Seconds per env step where the env says (the gripper's ``core.period``, MuJoCo's ``dt``), else 1."""
    u = env.unwrapped
    for obj, name in ((u, "period"), (getattr(u, "core", None), "period"), (u, "dt")):
        value = getattr(obj, name, None)
        if isinstance(value, (int, float)) and value > 0:
            return float(value)
    return 1.0


def _flatten_info(info: dict, prefix: str = "") -> dict[str, Any]:
    out = {}
    for key, value in info.items():
        if key == "metrics":
            continue
        if isinstance(value, dict):
            out.update(_flatten_info(value, f"{prefix}{key}."))
        elif isinstance(value, (int, float, np.floating, np.integer, bool, np.bool_)):
            out[prefix + key] = float(value)
        elif isinstance(value, (tuple, list, np.ndarray)) and 0 < len(value) <= 8:
            arr = np.asarray(value)
            if arr.dtype.kind in "fiub":
                out[prefix + key] = arr.astype(float).ravel()
    return out


def _task_reward(env: gym.Env) -> TaskReward | None:
    while isinstance(env, gym.Wrapper):
        if isinstance(env, TaskReward):
            return env
        env = env.env
    return None


def run_episode(env: gym.Env, policy, seed: int, options: dict | None, record: bool = False):
    """One episode; returns ``(metrics, trace)`` (trace: per-step arrays of numeric info, reward). The return
    and the traced reward are the env's own (its :class:`TaskReward`, when the env has one), not what an agent's
    reward-shaping wrappers make of it."""
    task = _task_reward(env)
    if hasattr(policy, "begin_episode"):
        policy.begin_episode(seed, options)
    obs, info = env.reset(seed=seed, options=options)
    state, start = None, np.ones((1,), dtype=bool)
    trace: dict[str, list] = {"reward": []}
    ret, steps = 0.0, 0
    while True:
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        if task is not None:
            reward = task.last_reward
        start = np.zeros((1,), dtype=bool)
        ret += float(reward)
        steps += 1
        if record:
            trace["reward"].append(float(reward))
            for key, value in _flatten_info(info).items():
                trace.setdefault(key, []).append(value)
        if terminated or truncated:
            break
    metrics = {k: _scalar(v) for k, v in (info.get("metrics") or {}).items()}
    metrics.setdefault("return", ret)
    metrics.setdefault("episode_steps", steps)
    return metrics, {k: np.asarray(v) for k, v in trace.items()}


def _scalar(v):
    if isinstance(v, (bool, np.bool_)):
        return float(bool(v))
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def held_out_object(env: gym.Env) -> dict | None:
    """The object the env sampled at its last reset, as reset options (for the report), if it says."""
    episode = getattr(env.unwrapped, "episode", None)
    if isinstance(episode, dict):
        out = {}
        if episode.get("ball_dict") is not None:
            out["ball"] = episode["ball_dict"]
        for key in ("target_force",):
            if key in episode:
                out[key] = _scalar(episode[key])
        return out or None
    return None


def add_derived_metrics(rows: dict[str, list], period: float, env_id: str | None = None,
                        full_duration: float | None = None) -> None:
    """Metrics computed from the env's, in place, identically for every policy.

    * ``first_impact_ratio`` = first_impact_force / target_force (how hard the first impact is relative to the grip
      asked for) and ``first_impact_error`` = |ratio - 1| (how far the first impact is from the target, relative) where
      the env does not report it (the gripper envs do: never touching scores the worst value there, not 1);
    * for a metric that is infinite in some episode (``settle_time`` when the force never settles, and every
      diverged episode), ``<m>_capped`` replaces inf by the full episode duration ``full_duration`` (never the
      shorter length of a diverged episode, so diverging never scores better than never settling), and
      ``<m>_finite`` is the fraction of episodes where it is finite;
    * ``composite`` (:data:`COMPOSITE`, lower is better) where the env has one, and each of its terms as
      ``composite[<term>]`` (:func:`composite_terms`; they sum to it), so a report shows which term moves it.
    """
    all_rows = [r for rs in rows.values() for r in rs]
    for r in all_rows:
        m = r["metrics"]
        if m.get("first_impact_force") is not None and m.get("target_force"):
            m["first_impact_ratio"] = m["first_impact_force"] / m["target_force"]
            m.setdefault("first_impact_error", abs(m["first_impact_ratio"] - 1.0))
        if env_id in COMPOSITE:
            terms = composite_terms(env_id, m)
            m["composite"] = composite_score(env_id, m)
            m.update({f"composite[{name}]": v for name, v in terms.items()})
    names = {k for r in all_rows for k in r["metrics"]}
    for name in sorted(names):
        values = [r["metrics"].get(name) for r in all_rows]
        if any(v is not None and math.isinf(v) for v in values):
            for r in all_rows:
                v = r["metrics"].get(name)
                if v is None:
                    continue
                cap = full_duration if full_duration is not None else r["metrics"]["episode_steps"] * period
                r["metrics"][name + "_finite"] = float(math.isfinite(v))
                r["metrics"][name + "_capped"] = v if math.isfinite(v) else cap


#: What "beats the baseline" means per env (the records' ``criteria``, see
#: :class:`impedance_envs.registry.EnvRecord`): every ``primary`` metric significantly better and no ``guard``
#: metric significantly worse.
CRITERIA = {r.id: r.criteria for r in ENVS if r.criteria is not None}
#: Non-inferiority margins of guards (the records' ``guard_margins``; metric units), per env.
GUARD_MARGINS = {r.id: dict(r.guard_margins) for r in ENVS if r.guard_margins}
#: Composite score per env, lower is better (the records' ``composite``, defined in
#: :class:`impedance_envs.registry.EnvRecord`).
COMPOSITE: dict[str, Composite] = {r.id: r.composite for r in ENVS if r.composite is not None}


def headroom_value(analog: float | None, oracle: float | None, policy: float | None) -> float | None:
    """(analog - policy) / (analog - oracle): 1 = as good as the privileged oracle, 0 = no better than analog, < 0
    worse; None where a value is missing or analog and oracle tie."""
    if None in (analog, oracle, policy) or abs(analog - oracle) < 1e-12:
        return None
    return (analog - policy) / (analog - oracle)


def _headroom_names(results: dict, analog: str) -> list[str]:
    crit = CRITERIA.get(results["env"], {})
    names = ["composite", "success"] + [m for role in ("primary", "guards") for m, _ in crit.get(role, [])]
    return [n for n in dict.fromkeys(names) if n in results["policies"][analog]["summary"]]


def headroom(results: dict, analog: str = "analog", oracle: str = "oracle") -> dict[str, dict]:
    """Headroom captured per policy and metric, :func:`headroom_value` of the summary means; for the composite, the
    success rate and the metrics of :data:`CRITERIA`."""
    pols = results["policies"]
    if analog not in pols or oracle not in pols:
        return {}
    names = _headroom_names(results, analog)
    return {label: {n: headroom_value(*(pols[x]["summary"][n]["mean"] for x in (analog, oracle, label)))
                    for n in names}
            for label in pols if label not in (analog, oracle)}


def headroom_intervals(results: dict, analog: str = "analog", oracle: str = "oracle", n_resamples: int = 2000,
                       seed: int = 0) -> dict[str, dict]:
    """95 % interval of each :func:`headroom` entry: a paired bootstrap over the objects (``scipy.stats.bootstrap``,
    percentile method, ``n_resamples``, seeded), analog's, the oracle's and the policy's episodes of one object
    resampled together (matched by object and episode; an episode where any of the three is not finite is left
    out). [None, None] where the statistic is undefined (analog and oracle tie) or fewer than 3 episodes remain."""
    from scipy import stats

    pols = results["policies"]
    if analog not in pols or oracle not in pols:
        return {}

    def keyed(label: str) -> dict:
        return {(r["object"], r["episode"]): r["metrics"] for r in pols[label]["rows"]}

    a_rows, o_rows = keyed(analog), keyed(oracle)

    def ratio(a, o, v, axis=-1):
        return (a.mean(axis=axis) - v.mean(axis=axis)) / (a.mean(axis=axis) - o.mean(axis=axis))

    out = {}
    for label in pols:
        if label in (analog, oracle):
            continue
        v_rows, row = keyed(label), {}
        for n in _headroom_names(results, analog):
            trip = [(a_rows[k].get(n), o_rows[k].get(n), v.get(n)) for k, v in v_rows.items()
                    if k in a_rows and k in o_rows]
            x = np.array([t for t in trip if all(e is not None and math.isfinite(e) for e in t)], dtype=float)
            if len(x) < 3 or abs(x[:, 0].mean() - x[:, 1].mean()) < 1e-12:
                row[n] = [None, None]
                continue
            ci = stats.bootstrap((x[:, 0], x[:, 1], x[:, 2]), ratio, paired=True, vectorized=True,
                                 n_resamples=n_resamples, method="percentile",
                                 rng=np.random.default_rng(seed)).confidence_interval
            row[n] = [float(ci.low), float(ci.high)]
        out[label] = row
    return out


def verdicts(env_id: str, paired_results: dict[str, dict]) -> dict[str, dict]:
    """Per policy compared with the reference: the :data:`CRITERIA` checks and an overall ``beats``."""
    crit = CRITERIA.get(env_id)
    if not crit:
        return {}
    margins = GUARD_MARGINS.get(env_id, {})
    out = {}
    for label, diffs in paired_results.items():
        checks = {}
        for role in ("primary", "guards"):
            for metric, sign in crit[role]:
                margin = margins.get(metric, 0.0) if role == "guards" else 0.0
                d = diffs.get(metric)
                if d is None and metric.endswith("_capped"):  # never infinite here: the metric itself
                    metric = metric[: -len("_capped")]
                    d = diffs.get(metric)
                if d is None or d["mean"] is None:
                    checks[metric] = {"role": role, "ok": False, "why": "missing"}
                    continue
                lo, hi = d["ci95"]
                better = (lo > 0) if sign > 0 else (hi < 0)
                worse = (hi < 0) if sign > 0 else (lo > 0)
                # a guard with a margin fails only when the whole interval is worse by more than the margin
                beyond = (hi < -margin) if sign > 0 else (lo > margin)
                ok = better if role == "primary" else not beyond
                checks[metric] = {"role": role, "ok": bool(ok), "difference": d["mean"], "ci95": d["ci95"],
                                  "significantly_better": bool(better), "significantly_worse": bool(worse)}
                if margin:
                    checks[metric]["margin"] = margin
        out[label] = {"beats_reference": all(c["ok"] for c in checks.values()), "checks": checks}
    return out


# --- statistics --------------------------------------------------------------------------------------


def t_interval(values) -> dict[str, Any]:
    """Mean and 95 % Student-t interval of the finite entries (interval is the mean itself for n = 1)."""
    from scipy import stats

    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    n = int(x.size)
    if n == 0:
        return {"mean": None, "ci95": [None, None], "n": 0}
    mean = float(x.mean())
    if n == 1:
        return {"mean": mean, "ci95": [mean, mean], "n": 1}
    half = float(stats.t.ppf(0.975, n - 1) * x.std(ddof=1) / math.sqrt(n))
    return {"mean": mean, "ci95": [mean - half, mean + half], "n": n}


def summarize(rows: list[dict], metric_names: list[str]) -> dict[str, dict]:
    return {m: t_interval([r["metrics"].get(m) for r in rows]) for m in metric_names}


def paired(rows_a: list[dict], rows_b: list[dict], metric_names: list[str]) -> dict[str, dict]:
    """``a - b`` per metric on the same (object, episode), with its 95 % interval."""
    b_by_key = {(r["object"], r["episode"]): r for r in rows_b}
    out = {}
    for m in metric_names:
        diffs = []
        for r in rows_a:
            other = b_by_key.get((r["object"], r["episode"]))
            va, vb = r["metrics"].get(m), other["metrics"].get(m) if other else None
            if va is not None and vb is not None and math.isfinite(va) and math.isfinite(vb):
                diffs.append(va - vb)
        out[m] = t_interval(diffs)
    return out


# --- plots -------------------------------------------------------------------------------------------


def plot_metrics(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = list(results["policies"])
    metrics = results["metric_names"]
    cols = min(4, len(metrics))
    rows = math.ceil(len(metrics) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for ax, m in zip(axes.flat, metrics, strict=False):
        means, lo, hi = [], [], []
        for label in labels:
            s = results["policies"][label]["summary"][m]
            mean = s["mean"] if s["mean"] is not None else np.nan
            means.append(mean)
            lo.append(mean - (s["ci95"][0] if s["ci95"][0] is not None else np.nan))
            hi.append((s["ci95"][1] if s["ci95"][1] is not None else np.nan) - mean)
        ax.bar(range(len(labels)), means, yerr=[lo, hi], capsize=3, color=[f"C{i}" for i in range(len(labels))])
        ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=7)
        ax.set_title(m, fontsize=9)
    for ax in list(axes.flat)[len(metrics):]:
        ax.axis("off")
    fig.suptitle(f"{results['env']}: mean and 95 % interval over {results['n_episodes']} episodes", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_time_response(traces: dict[str, dict], period: float, title: str, path: Path,
                       target_force: float | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = [k for k in TRACE_KEYS if any(k in t for t in traces.values())]
    if not keys:  # a generic env: the reward
        keys = ["reward"]
    fig, axes = plt.subplots(len(keys), 1, figsize=(7, 2.2 * len(keys)), sharex=True, squeeze=False)
    for ax, key in zip(axes[:, 0], keys, strict=False):
        for i, (label, trace) in enumerate(traces.items()):
            if key not in trace:
                continue
            y = trace[key]
            t = np.arange(1, len(y) + 1) * period * 1e3
            if y.ndim == 1:
                ax.plot(t, y, color=f"C{i}", lw=1, label=label)
            else:
                for j in range(y.shape[1]):
                    ax.plot(t, y[:, j], color=f"C{i}", lw=1, ls=("-", "--")[j % 2],
                            label=label if j == 0 else None)
        if target_force is not None and key.endswith("force"):
            ax.axhline(target_force, color="k", lw=0.8, ls=":", label="target")
        ax.set_ylabel(key.split(".")[-1] + (" (solid L, dashed R)" if key.endswith("force") else ""), fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    axes[0, 0].set_title(title, fontsize=9)
    axes[-1, 0].set_xlabel("time [ms]" if period != 1 else "step")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- main --------------------------------------------------------------------------------------------


def load_objects(path: str) -> list:
    """The ``--objects`` file: a non-empty JSON list whose entries are reset-option dicts (or null: drawn by
    the held-out sampler)."""
    try:
        objects = json.loads(Path(path).read_text())
    except OSError as exc:
        raise UsageError(f"--objects {path}: cannot read it ({exc.strerror or exc})") from None
    except json.JSONDecodeError as exc:
        raise UsageError(f"--objects {path}: not valid JSON ({exc})") from None
    if not isinstance(objects, list) or not objects:
        raise UsageError(f"--objects {path}: expected a non-empty JSON list of reset options, got {objects!r:.80}")
    for k, o in enumerate(objects):
        if o is not None and not isinstance(o, dict):
            raise UsageError(f"--objects {path}: entry {k} must be a dict of reset options or null, got {o!r:.80}")
    return objects


def check_args(args: Args) -> None:
    """Counts and ids a comparison cannot run with (UsageError naming the argument)."""
    if not args.policies:
        raise UsageError("--policies: give at least one policy (a baseline name or an SB3 zip)")
    for name, low in (("n_objects", 1), ("episodes", 1), ("plot_objects", 0)):
        if getattr(args, name) < low:
            raise UsageError(f"--{name.replace('_', '-')} must be >= {low}, got {getattr(args, name)}")
    with blame(f"--env {args.env}", gym.error.Error):
        gym.spec(args.env)


def compare(args: Args) -> dict:
    from tqdm import tqdm

    check_args(args)
    with blame("--env-kwargs", yaml.YAMLError):
        env_kwargs = yaml.safe_load(args.env_kwargs) or {}
    if not isinstance(env_kwargs, dict):
        raise UsageError(f"--env-kwargs must be a YAML/JSON dict, got {args.env_kwargs!r}")
    specs = [load_policy(p, args.env, env_kwargs, args.oracle) for p in args.policies]
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        raise UsageError(f"--policies: two policies share the label {labels}: put the zips in differently named "
                         "run dirs")
    objects = load_objects(args.objects) if args.objects else [None] * args.n_objects
    reference = args.reference or next((s.label for s in specs if s.kind == "baseline"), labels[0])
    if reference not in labels:
        raise UsageError(f"--reference {reference}: not one of the policies' labels {labels}")
    # every env builds and accepts every object before anything is written
    for spec in specs:
        with blame("--env-kwargs" if spec.kind == "baseline" else f"--policies {spec.label}"):
            env = spec.make_env(args.env)
        for k, options in enumerate(objects):
            if options is not None:
                with blame(f"--objects {args.objects}: entry {k}"):
                    env.reset(seed=args.seed, options=options)
        env.close()

    out = output_dir(args.out, "--out")
    rows: dict[str, list] = {s.label: [] for s in specs}
    traces: dict[int, dict[str, dict]] = {}
    used_objects: list = [None] * len(objects)
    period, full_duration = 1.0, None
    total = len(specs) * len(objects) * args.episodes
    with tqdm(total=total, desc=f"compare {args.env}", unit="ep") as bar:
        for spec in specs:
            env = spec.make_env(args.env)
            period = env_period(env)
            if env.spec is not None and env.spec.max_episode_steps:
                full_duration = env.spec.max_episode_steps * period
            policy = spec.build(env)
            for k, options in enumerate(objects):
                for e in range(args.episodes):
                    seed = args.seed + k * args.episodes + e
                    record = e == 0 and k < args.plot_objects
                    metrics, trace = run_episode(env, policy, seed, options, record=record)
                    if options is None and used_objects[k] is None:
                        used_objects[k] = held_out_object(env)
                    rows[spec.label].append({"object": k, "episode": e, "seed": seed, "metrics": metrics})
                    if record:
                        traces.setdefault(k, {})[spec.label] = trace
                    bar.update()
            env.close()

    add_derived_metrics(rows, period, args.env, full_duration)
    metric_names = sorted({m for rs in rows.values() for r in rs for m in r["metrics"]})
    results = {
        "env": args.env,
        "policies": {label: {"kind": s.kind, "source": p, "summary": summarize(rows[label], metric_names),
                             "rows": rows[label]} for label, s, p in zip(labels, specs, args.policies, strict=True)},
        "reference": reference,
        "paired_vs_reference": {label: paired(rows[label], rows[reference], metric_names)
                                for label in labels if label != reference},
        "verdict_vs_reference": None,
        "metric_names": metric_names,
        "n_episodes": len(objects) * args.episodes,
        "objects": objects if args.objects else used_objects,
        "objects_source": args.objects or f"held-out sampler, seeds {args.seed}..",
        "command": vars(args),
    }
    results["verdict_vs_reference"] = verdicts(args.env, results["paired_vs_reference"])
    results["composite_definition"] = COMPOSITE.get(args.env, (None,))[0]
    results["headroom_captured"] = headroom(results)  # always against analog, whatever the --reference
    results["headroom_captured_ci95"] = headroom_intervals(results)
    if all(o is not None for o in results["objects"]):  # replayable with --objects <out>/objects.json
        (out / "objects.json").write_text(json.dumps(results["objects"], indent=1, default=_json_default))
    (out / "results.json").write_text(json.dumps(results, indent=1, default=_json_default))
    (out / "summary.md").write_text(markdown_summary(results))
    plot_metrics(results, out / "metrics.png")
    for k, tr in traces.items():
        target = rows[labels[0]][k * args.episodes]["metrics"].get("target_force")
        plot_time_response(tr, period, f"{args.env}, object {k}", out / f"time_response_{k}.png", target)
    return results


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    return str(o)


def _headroom_cell(value: float | None, ci: list | None) -> str:
    if value is None:
        return "-"
    if ci is None or None in ci:
        return f"{value:.3f}"
    return f"{value:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"


def markdown_summary(results: dict) -> str:
    """The report as markdown: mean [95 % interval] per metric and policy, headroom captured, verdicts."""
    labels = list(results["policies"])
    crit = CRITERIA.get(results["env"], {})
    first = ["composite", "success"] + [m if m in results["metric_names"] else m.replace("_capped", "")
                                        for role in ("primary", "guards") for m, _ in crit.get(role, [])]
    names = [m for m in dict.fromkeys(first) if m in results["metric_names"]]
    terms = [m for m in results["metric_names"] if m.startswith("composite[")]
    names += [m for m in results["metric_names"] if m not in names and m not in terms]
    lines = [f"# {results['env']}: {results['n_episodes']} episodes ({results['objects_source']})", ""]
    if results.get("composite_definition"):
        lines += [f"composite (lower is better) = {results['composite_definition']}", ""]
    lines += ["| metric | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for m in names:
        cells = []
        for label in labels:
            s = results["policies"][label]["summary"].get(m, {})
            cells.append("-" if s.get("mean") is None else f"{s['mean']:.4g} [{s['ci95'][0]:.4g}, {s['ci95'][1]:.4g}]")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    paired_terms = {label: d for label, d in results.get("paired_vs_reference", {}).items()
                    if all(d.get(t, {}).get("mean") is not None for t in terms)}
    if terms and paired_terms:
        ref = results["reference"]
        lines += ["", f"The composite by term (each min(|metric| / scale, cap); they sum to it): {ref}'s mean, and "
                  f"each policy's paired mean difference from {ref}:", "",
                  "| term | " + ref + " | " + " | ".join(paired_terms) + " |", "|---|---|" + "---|" * len(paired_terms)]
        for t in terms + ["composite"]:
            base = results["policies"][ref]["summary"][t]["mean"]
            lines.append(f"| {t} | {base:.4g} | " + " | ".join(f"{d[t]['mean']:+.4g}" for d in paired_terms.values())
                         + " |")
    hr = results.get("headroom_captured") or {}
    if hr:
        keys = list(next(iter(hr.values())))
        ci = results.get("headroom_captured_ci95") or {}
        lines += ["", "Headroom captured = (analog - policy) / (analog - oracle), on the means (1 = oracle, "
                  "0 = analog)" + (", [95 % paired bootstrap interval over the objects]" if ci else "") + ":", "",
                  "| policy | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys)]
        for label, row in hr.items():
            lines.append(f"| {label} | " + " | ".join(_headroom_cell(row[k], ci.get(label, {}).get(k)) for k in keys)
                         + " |")
    margins = GUARD_MARGINS.get(results["env"])
    if margins and results.get("verdict_vs_reference"):
        lines += ["", "Guards with a non-inferiority margin (worse only beyond it; `eval.compare.GUARD_MARGINS`): "
                  + ", ".join(f"{m} {v:.4g}" for m, v in margins.items())]
    for label, v in (results.get("verdict_vs_reference") or {}).items():
        lines += ["", f"{label} beats {results['reference']} by eval.compare.CRITERIA: **{v['beats_reference']}**"]
    return "\n".join(lines) + "\n"


def print_summary(results: dict) -> None:
    ref = results["reference"]
    for m in results["metric_names"]:
        cells = []
        for label, p in results["policies"].items():
            s = p["summary"][m]
            if s["mean"] is not None:
                cells.append(f"{label}={s['mean']:.4g} [{s['ci95'][0]:.4g}, {s['ci95'][1]:.4g}]")
        print(f"{m:>22}: " + "  ".join(cells))
    for label, d in results["paired_vs_reference"].items():
        print(f"\n{label} - {ref} (paired, 95 % interval):")
        for m, s in d.items():
            if s["mean"] is not None:
                print(f"{m:>22}: {s['mean']:+.4g} [{s['ci95'][0]:+.4g}, {s['ci95'][1]:+.4g}]  n={s['n']}")


def print_verdicts(results: dict) -> None:
    for label, v in (results.get("verdict_vs_reference") or {}).items():
        print(f"\n{label} beats {results['reference']}: {v['beats_reference']}")
        for metric, c in v["checks"].items():
            if "ci95" in c:
                margin = f" (margin {c['margin']:.4g})" if c.get("margin") else ""
                print(f"  {c['role']:>7} {metric}: {c['difference']:+.4g} [{c['ci95'][0]:+.4g}, {c['ci95'][1]:+.4g}]"
                      f"{margin} -> {'ok' if c['ok'] else 'FAIL'}")


def main(argv: list[str] | None = None) -> None:
    def body(args: Args) -> None:
        results = compare(args)
        print_summary(results)
        print_verdicts(results)
        print(f"\nwrote {Path(args.out) / 'results.json'}")

    run_cli(Args, body, argv, description=__doc__)


if __name__ == "__main__":
    main()
