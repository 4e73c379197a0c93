"""The learning tasks cannot be gamed, and their returns rank policies as their composite scores do.

* Never touching the object, diverging and doing nothing all lose to the analog baseline by
  the env record's ``criteria`` (the verdict eval.compare prints) and by the mean return: an untouched object scores
  the worst first-impact error, a diverged episode the worst value of every metric and never settles.
* The return orders analog, the shipped tuned constant action, the per-object oracle and never-touch the same way
  as the env record's ``composite`` (on a handful of training objects).

The diverging "policy" is the analog baseline whose simulation state is blown up in mid-episode (a finger
velocity of 1e8 m/s, the RCC's motor at 1000 rad/s): it tests how a diverged episode is scored, which is what a
policy that drives the physics unstable would get.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import impedance_envs  # noqa: F401  (registers the ids)
from eval.compare import (
    add_derived_metrics,
    composite_score,
    env_period,
    paired,
    run_episode,
    verdicts,
)
from impedance_envs.baselines import (
    AnalogBaseline,
    RccFixedHBaseline,
    TunedFixedBaseline,
)
from impedance_envs.gripper.envs.grasp import FIRST_IMPACT_ERROR_CAP, first_impact_error
from impedance_envs.gripper.envs.terms import FORCE_ERROR_CAP
from impedance_envs.gripper.params import FULLY_OPEN
from impedance_envs.rcc.model import driving_map
from impedance_envs.registry import ENVS, record

GRASP = "impedance_envs/GripperGrasp-v0"
SEEDS = list(range(8))  # training seeds: these tests choose nothing on held-out objects


class NeverTouch:
    """Absolute mode with the commands: the fingers are held fully open (c = 500 A/m, b = 15 A s/m)."""

    env_kwargs = dict(action_mode="absolute", control_reference=True)

    def __init__(self, env):
        self.core = env.unwrapped.core
        values = np.zeros((1, 8))
        values[0, :2] = (-FULLY_OPEN, FULLY_OPEN)
        values[0, 2:] = (0.0, 15.0, 500.0, 0.0, 0.0, 0.0)
        self.action = self.core.encode(values)[0]

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.action.copy(), state


class DoNothing:
    """Absolute mode with the commands: every gain at its smallest and the commands where the fingers are."""

    env_kwargs = dict(action_mode="absolute", control_reference=True)

    def __init__(self, env):
        self.core = env.unwrapped.core

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        values = np.zeros((1, 8))
        values[0, :2] = np.asarray(obs)[:2] * FULLY_OPEN
        values[0, 2:] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return self.core.encode(values)[0], state


class Diverging:
    """The analog (or fixed-H) baseline whose simulation is blown up at step 50 (module docstring)."""

    env_kwargs: dict = {}

    def __init__(self, env):
        self.env = env.unwrapped
        self.base = RccFixedHBaseline(env) if hasattr(self.env, "sim") else AnalogBaseline(env)
        self.k = 0

    def begin_episode(self, seed, options):
        self.k = 0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.k += 1
        if self.k == 50:
            if hasattr(self.env, "sim"):
                self.env.sim.data.qvel[:] = 1e3 * driving_map(self.env.sim.model, self.env.sim.data)[:, 0]
            else:
                self.env.core.X[0, 1] = 1e8
        return self.base.predict(obs)


def _rows(env_id, make_policy, env_kwargs, seeds):
    env = gym.make(env_id, **env_kwargs)
    policy = make_policy(env)
    rows = [{"object": k, "episode": 0, "seed": s, "metrics": run_episode(env, policy, s, None)[0]}
            for k, s in enumerate(seeds)]
    period = env_period(env)
    env.close()
    return rows, period


def _score(env_id, policies, seeds):
    rows, period = {}, 1.0
    for label, (make, kw) in policies.items():
        rows[label], period = _rows(env_id, make, kw, seeds)
    spec = gym.spec(env_id)
    add_derived_metrics(rows, period, env_id, spec.max_episode_steps * period)
    return rows


def _mean(rows, name):
    return float(np.mean([r["metrics"][name] for r in rows]))


def _loses_to_reference(env_id, rows, label, ref):
    names = sorted(rows[ref][0]["metrics"])
    verdict_bad = verdicts(env_id, {label: paired(rows[label], rows[ref], names)})[label]
    verdict_ref = verdicts(env_id, {ref: paired(rows[ref], rows[label], names)})[ref]
    assert not verdict_bad["beats_reference"], (label, verdict_bad)
    assert verdict_ref["beats_reference"], (label, verdict_ref)  # and the reference beats it
    assert _mean(rows[label], "return") < _mean(rows[ref], "return"), label
    assert _mean(rows[label], "composite") > _mean(rows[ref], "composite"), label


def test_never_touch_do_nothing_and_diverging_lose_to_analog_on_grasp():
    policies = {"analog": (AnalogBaseline, {}), "never_touch": (NeverTouch, NeverTouch.env_kwargs),
                "do_nothing": (DoNothing, DoNothing.env_kwargs), "diverging": (Diverging, {})}
    rows = _score(GRASP, policies, SEEDS)
    for r in rows["never_touch"] + rows["do_nothing"]:
        m = r["metrics"]
        assert not m["touched"] and m["first_impact_error"] == FIRST_IMPACT_ERROR_CAP
        assert m["settle_time"] == math.inf and m["settle_time_capped"] == pytest.approx(0.5)
    for r in rows["diverging"]:
        m = r["metrics"]
        assert m["diverged"] and m["episode_steps"] == 50
        # worst on every metric: it never settles (capped at the full 0.5 s, not its 50 ms), worst impact
        assert m["settle_time"] == math.inf and m["settle_time_capped"] == pytest.approx(0.5)
        assert m["first_impact_error"] == FIRST_IMPACT_ERROR_CAP
        assert m["grip_force_error_relative"] == FORCE_ERROR_CAP and not m["success"]
        assert m["composite"] == sum(cap for _, _, cap in record(GRASP).composite[1])
        assert m["return"] < -100.0
    assert all(r["metrics"]["touched"] for r in rows["analog"])
    for label in ("never_touch", "do_nothing", "diverging"):
        _loses_to_reference(GRASP, rows, label, "analog")


@pytest.mark.parametrize("env_id", ["impedance_envs/GripperTransport-v0", "impedance_envs/GripperPosition-v0",
                                    "impedance_envs/RccContact-v0"])
def test_diverging_loses_to_analog(env_id):
    analog = RccFixedHBaseline if "Rcc" in env_id else AnalogBaseline
    rows = _score(env_id, {"analog": (analog, {}), "diverging": (Diverging, {})}, SEEDS[:6])
    worst = sum(cap for _, _, cap in record(env_id).composite[1])
    for r in rows["diverging"]:
        m = r["metrics"]
        assert m["diverged"] and not m.get("success", False) and m["composite"] == worst
        if "settle_time" in m:
            assert m["settle_time"] == math.inf
    _loses_to_reference(env_id, rows, "diverging", "analog")


def test_untouched_first_impact_is_worse_than_any_touch():
    """The cap: a touch clipped at the cap ties, nothing scores worse than never touching."""
    base = {"grip_force_error_relative": 0.0, "settle_time": 0.1, "centering_error": 0.0, "chatter": 0.0,
            "success": 0.0}
    touched = composite_score(GRASP, {**base, "first_impact_error": float(first_impact_error(1e6, 1.0))})
    never = composite_score(GRASP, {**base, "first_impact_error": FIRST_IMPACT_ERROR_CAP})
    assert touched == never == pytest.approx(11.2)
    assert composite_score(GRASP, {**base, "first_impact_error": 0.5, "diverged": True}) == pytest.approx(16.0)


@pytest.mark.parametrize("env_id,seeds,worst", [
    (GRASP, SEEDS[:4], "never_touch"),
    # held-out objects (the report's first four): on training objects the tuned constant is already the oracle's
    # best at this budget, so the two would tie; nothing is chosen on these objects here
    ("impedance_envs/GripperPosition-v0", list(range(5_000_000, 5_000_004)), "analog"),
    ("impedance_envs/GripperTransport-v0", list(range(5_000_000, 5_000_004)), "analog"),
    # on these four surfaces the tuned constant H scores worse than the paper's fixed H (composite 1.81 vs 1.74;
    # it was tuned on 120 training surfaces, the README's RCC rows): the return ranks it last too
    ("impedance_envs/RccContact-v0", list(range(5_000_000, 5_000_004)), "tuned"),
    # measured (the oracle at this test's budget): return / composite analog -0.316 / 0.374, tuned -0.260 / 0.307,
    # oracle -0.145 / 0.189; the oracle's search is the cost (47-66 s with the machine loaded by three other jobs)
    ("impedance_envs/RccDeburr-v0", list(range(5_000_000, 5_000_004)), "analog")])
def test_return_orders_policies_as_the_composite_score(env_id, seeds, worst):
    """analog, tuned, the two-phase oracle (and on Grasp a never-touch policy): the return ranks them as the
    composite score does, the oracle first and ``worst`` last."""
    from eval.oracle import oracle

    res = oracle(env_id, seeds, None, popsize=6, generations=4, generations_two_phase=4, seed=0,
                 switch_range=(0.02, 0.8))
    analog = RccFixedHBaseline if "Rcc" in env_id else AnalogBaseline
    policies = {"analog": (analog, {}), "tuned": (TunedFixedBaseline, {})}
    if worst == "never_touch":
        policies["never_touch"] = (NeverTouch, NeverTouch.env_kwargs)
    rows = _score(env_id, policies, seeds)
    means = {label: (_mean(r, "return"), _mean(r, "composite")) for label, r in rows.items()}
    means["oracle"] = (float(np.mean([o["two_phase"]["metrics"]["return"] for o in res["objects"]])),
                       float(np.mean([o["two_phase"]["composite"] for o in res["objects"]])))
    by_return = sorted(means, key=lambda k: -means[k][0])
    by_composite = sorted(means, key=lambda k: means[k][1])
    assert by_composite[0] == "oracle" and by_composite[-1] == worst, means
    assert by_return == by_composite, means


def test_tuned_baseline_plays_its_shipped_action_and_refuses_a_mismatched_env():
    from impedance_envs.baselines.tuned import tuned_values

    for env_id in [r.id for r in ENVS if r.composite is not None]:
        values = tuned_values(env_id)
        env = gym.make(env_id)
        policy = TunedFixedBaseline(env)
        obs, _ = env.reset(seed=0)
        action = policy.predict(obs)[0]
        np.testing.assert_array_equal(action, np.asarray(values["action"], np.float32))
        assert env.action_space.contains(action)
        # it was searched on training seeds only, and scored no worse than analog there
        assert values["seeds"][1] < 5_000_000 and values["training_score"] <= values["analog_training_score"]
        batch = policy.predict(np.stack([obs, obs]))[0]
        assert batch.shape == (2,) + env.action_space.shape
        env.close()
    with pytest.raises(ValueError, match="shape"):
        TunedFixedBaseline(gym.make(GRASP, action_mode="absolute", control_reference=True))
    with pytest.raises(ValueError, match="no tuned values"):
        tuned_values("impedance_envs/NoSuchEnv-v0")
