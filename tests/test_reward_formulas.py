"""Every reward term of every registered env against the formula of its class docstring ("## Rewards"),
recomputed here from what the env reports (``info["privileged"]``, ``info["contact_force"]``, the reset
options the test chose, the recorded physics steps) -- never from the env's own reward slots -- plus a forced
divergence per env whose penalty must appear in the reward with the documented weight and end the episode.

The documented weights are written out here on purpose: a change of a default weight must change a docstring
and this file together.
"""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import impedance_envs  # noqa: F401  (registers the ids)
from impedance_envs.gripper import GripperParams
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.rcc.deburr import DeburrParams
from impedance_envs.rcc.envs import H_N_MAX, RccContactEnv, RccDeburrEnv
from impedance_envs.rcc.model import driving_map
from impedance_envs.registry import composite_score

#: registered id -> the test functions below that check its reward formula (tests/test_registered_envs.py
#: fails for a registered id missing here)
CHECKED_ENVS = {
    "impedance_envs/GripperGrasp-v0": ("test_gripper_reward_terms_follow_the_docstring",
                                       "test_gripper_divergence_is_penalized_and_terminates"),
    "impedance_envs/GripperTransport-v0": ("test_gripper_reward_terms_follow_the_docstring",
                                           "test_gripper_divergence_is_penalized_and_terminates"),
    "impedance_envs/GripperPosition-v0": ("test_gripper_reward_terms_follow_the_docstring",
                                          "test_gripper_divergence_is_penalized_and_terminates"),
    "impedance_envs/RccContact-v0": ("test_rcc_contact_reward_terms_follow_the_docstring",
                                     "test_rcc_contact_divergence_is_penalized_and_terminates"),
    "impedance_envs/RccDeburr-v0": ("test_rcc_deburr_reward_terms_follow_the_docstring",),
}

# --- the gripper (Brown 1985): docstrings of GripperGraspEnv, GripperTransportEnv, GripperPositionEnv ---

#: documented weights and the centering scale [m] of each force task
FORCE_TASKS = {
    "impedance_envs/GripperGrasp-v0": dict(impact_name="impact", centering_scale=0.01,
                                           w=dict(force=1.0, impact=1.0, centering=1.0, chatter=0.002,
                                                  diverged=100.0)),
    "impedance_envs/GripperTransport-v0": dict(impact_name="overshoot", centering_scale=1e-3,
                                               w=dict(force=1.0, overshoot=1.0, centering=0.1, chatter=0.002,
                                                      diverged=100.0)),
}
POSITION_W = dict(position=1.0, chatter=0.01, composite=1.0, diverged=100.0)
POSITION_SCALE = 0.01  # 1 cm

#: off centre by 6 mm so that the two fingers touch at different times (the left- and right-finger forces
#: differ for tens of steps): a force term built from one finger is off by up to |F_L - F_R|/(2 F_target)
OFF_CENTRE_BALL = dict(radius=0.012, mass=0.3, stiffness=2e4, damping=2.0, position=0.006)
TRANSPORT_BALL = dict(radius=0.012, mass=0.3, stiffness=2e4, damping=2.0, position=0.0)


def _make(env_id, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, disable_env_checker=True, **kw)


class _GearFaces:
    """Gear-face switches recounted from recorded states: the face a gear presses is +1 / -1 when the
    motor-side travel rg*theta minus the finger position is past +H / -H (the backlash band, App. B), and a
    switch is a change between the two faces (the band's interior keeps the last face)."""

    def __init__(self, params: GripperParams):
        self.rg, self.H = params.pinion_radius, params.backlash
        self.last = [0.0, 0.0]

    def count(self, states: np.ndarray) -> int:
        n = 0
        for x in states:
            for side in range(2):
                slip = self.rg * x[2 + 4 * side] - x[4 * side]
                face = 1.0 if slip > self.H else (-1.0 if slip < -self.H else 0.0)
                if face != 0.0:
                    if self.last[side] != 0.0 and self.last[side] != face:
                        n += 1
                    self.last[side] = face
        return n


def _step_recorded(env, action):
    """One step plus the states and contact forces after each of its physics steps, from the recording
    (``record=True`` keeps the state *before* each physics step; the last one is the state after the step)."""
    obs, r, term, trunc, info = env.step(action)
    rec_x, rec_o = env.unwrapped._trace[-1][:2]
    end = env.unwrapped.core.X[0].copy()
    states = np.vstack([rec_x[1:], end[None]])
    fl, fr = info["privileged"]["contact_force"]
    forces = np.vstack([rec_o[1:, [dyn.O_FL, dyn.O_FR]], [[fl, fr]]])
    return obs, r, term, trunc, info, states, forces


class _FirstImpact:
    """The first impact recounted from the recorded contact forces (GripperGrasp-v0's docstring): it starts at
    the first physics step where either finger touches and ends at the first step after it where that finger's
    force is 0; the peak is the largest force of that finger in between."""

    def __init__(self):
        self.state, self.side, self.peak = 0, None, 0.0

    def update(self, forces: np.ndarray) -> bool:
        """Feed one step's (n_substeps, 2) forces; True if the first impact ended in this step."""
        before = self.state
        for fl, fr in forces:
            if self.state == 0 and (fl > 0 or fr > 0):
                self.state, self.side = 1, 0 if fl > 0 else 1
                self.peak = fl if fl > 0 else fr
            elif self.state == 1:
                f = (fl, fr)[self.side]
                if f > 0:
                    self.peak = max(self.peak, f)
                else:
                    self.state = 2
        return before < 2 and self.state == 2


def _expected_gripper_terms(env_id, info, states, forces, faces, target, diverged, n, done=False, impact=None,
                            paid=0.0):
    """The documented terms of one step (n steps per episode; ``done``: the episode's last step; ``paid``: the
    per-step terms of the episode's earlier steps); on the step that diverges the period is discarded
    (docstring): the terms are those of the last finite state (its contact force as the peak, no switches, no
    impact term)."""
    if diverged:
        switches, peak = 0, max(info["privileged"]["contact_force"])
    else:
        switches, peak = faces.count(states), float(forces.max())
    if env_id == "impedance_envs/GripperPosition-v0":
        x1, x2 = info["privileged"]["finger_position"]
        terms = {"reward_position": -POSITION_W["position"] * min((abs(x1 - target[0]) + abs(x2 - target[1]))
                                                                  / POSITION_SCALE, 2.0) / n,
                 "reward_chatter": -POSITION_W["chatter"] * switches,
                 "reward_composite": 0.0,
                 "reward_diverged": -POSITION_W["diverged"] if diverged else 0.0}
        if done or diverged:  # settles the return to minus the composite score of the episode's metrics
            this = terms["reward_position"] + terms["reward_chatter"]
            terms["reward_composite"] = POSITION_W["composite"] * (
                -composite_score(env_id, info["metrics"]) - paid - this)
        return terms
    spec = FORCE_TASKS[env_id]
    w = spec["w"]
    fl, fr = info["privileged"]["contact_force"]
    if env_id == "impedance_envs/GripperGrasp-v0":
        r_impact = 0.0
        if not diverged:
            ended = impact.update(forces)
            if ended or (done and impact.state == 1):
                r_impact = -w["impact"] * min(abs(impact.peak / target - 1.0), 10.0)
            elif done and impact.state == 0:
                r_impact = -w["impact"] * 10.0
    else:
        r_impact = -w[spec["impact_name"]] * min(max(0.0, peak - target) / target, 2.0) / n
    return {"reward_force": -w["force"] * min(abs(0.5 * (fl + fr) - target) / target, 2.0) / n,
            f"reward_{spec['impact_name']}": r_impact,
            "reward_centering": -w["centering"] * min(abs(info["privileged"]["ball_position"])
                                                      / spec["centering_scale"], 5.0) / n,
            "reward_chatter": -w["chatter"] * switches,
            "reward_diverged": -w["diverged"] if diverged else 0.0}


def _gripper_case(env_id):
    """(env kwargs, reset options, target) of a rollout that exercises every term."""
    if env_id == "impedance_envs/GripperGrasp-v0":
        return dict(duration=0.15), {"ball": OFF_CENTRE_BALL, "target_force": 6.0}, 6.0
    if env_id == "impedance_envs/GripperTransport-v0":
        opts = {"ball": TRANSPORT_BALL, "target_force": 6.0, "acceleration": 20.0, "frequency": 15.0}
        return dict(duration=0.15), opts, 6.0
    target = (-0.004, 0.012)
    return dict(duration=0.1), {"start": (-0.03, 0.025), "target": target}, target


def _assert_terms(info, r, expected, where):
    got = {k: v for k, v in info.items() if k.startswith("reward_")}
    assert set(got) == set(expected), where
    for k, v in expected.items():
        assert got[k] == pytest.approx(v, rel=1e-9, abs=1e-12), f"{where}: {k} = {got[k]!r}, documented {v!r}"
    assert r == pytest.approx(sum(expected.values()), rel=1e-9, abs=1e-12), f"{where}: reward"


@pytest.mark.parametrize("env_id", list(FORCE_TASKS) + ["impedance_envs/GripperPosition-v0"])
def test_gripper_reward_terms_follow_the_docstring(env_id):
    kwargs, options, target = _gripper_case(env_id)
    env = _make(env_id, record=True, **kwargs)
    env.reset(seed=0, options=options)
    faces = _GearFaces(env.unwrapped.params)
    impact = _FirstImpact()
    n = env.spec.max_episode_steps if env.spec.max_episode_steps else env.unwrapped.core.n_steps
    n = min(n, env.unwrapped.core.n_steps)
    rng = np.random.default_rng(0)
    seen = {}
    asym = 0.0
    paid = ret = 0.0
    for k in range(10_000):
        # the analog baseline (zero residual) alternating with random gain schedules
        a = np.zeros(env.action_space.shape, np.float32) if (k // 20) % 2 == 0 else \
            rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        _, r, term, trunc, info, states, forces = _step_recorded(env, a)
        assert not term
        expected = _expected_gripper_terms(env_id, info, states, forces, faces, target, False, n, trunc, impact,
                                           paid)
        _assert_terms(info, r, expected, f"{env_id} step {k}")
        paid += sum(v for name, v in expected.items() if name not in ("reward_composite", "reward_diverged"))
        ret += r
        for name, v in expected.items():
            seen[name] = min(seen.get(name, 0.0), v)
        fl, fr = info["privileged"]["contact_force"]
        asym = max(asym, abs(fl - fr))
        if trunc:
            break
    assert trunc
    # every term but the divergence penalty was exercised (non-zero) at least once
    assert all(v < 0 for name, v in seen.items() if name != "reward_diverged"), seen
    if env_id != "impedance_envs/GripperPosition-v0":
        assert asym > 0.5 * target  # the fingers' forces differ: the force term must use their mean
    else:  # the return is minus the composite score, to rounding
        assert ret == pytest.approx(-composite_score(env_id, info["metrics"]), rel=1e-12)


#: gear teeth of 1e12 N/m on the 23 g armature: omega*h = 130 at the 20 us physics step, far past RK4's
#: stability limit (|omega*h| < 2.8), so the integration blows up within the first steps
def _diverging_params(env_id):
    extra = {"sensor_snr_db": 90.0} if env_id == "impedance_envs/GripperPosition-v0" else {}
    return GripperParams(differentiator_tau=1e-4, gear_stiffness=1e12, **extra)


@pytest.mark.parametrize("env_id", list(FORCE_TASKS) + ["impedance_envs/GripperPosition-v0"])
def test_gripper_divergence_is_penalized_and_terminates(env_id):
    kwargs, options, target = _gripper_case(env_id)
    env = _make(env_id, record=True, params=_diverging_params(env_id), **kwargs)
    env.reset(seed=0, options=options)
    faces = _GearFaces(env.unwrapped.params)
    impact = _FirstImpact()
    n = env.unwrapped.core.n_steps
    paid = 0.0
    for k in range(100):
        prev = env.unwrapped.core.X[0].copy()
        obs, r, term, trunc, info, states, forces = _step_recorded(env, np.zeros(env.action_space.shape, np.float32))
        diverged = bool(term)
        expected = _expected_gripper_terms(env_id, info, states, forces, faces, target, diverged, n, trunc, impact,
                                           paid)
        _assert_terms(info, r, expected, f"{env_id} step {k}")
        paid += sum(v for name, v in expected.items() if name not in ("reward_composite", "reward_diverged"))
        if term or trunc:
            break
    assert term and not trunc and info["metrics"]["diverged"] and not info["metrics"]["success"]
    assert info["reward_diverged"] == -FORCE_TASKS.get(env_id, {"w": POSITION_W})["w"]["diverged"] == -100.0
    assert np.all(np.isfinite(obs)) and math.isfinite(r)
    np.testing.assert_array_equal(env.unwrapped.core.X[0], prev)  # the last finite state is kept


def test_batched_gripper_divergence_rewards_equal_the_single_envs():
    """The batched env assembles its reward separately (a row sum): on a diverging batch it must pay the
    same rewards, divergence penalty included, as single envs checked above against the docstring."""
    env_id = "impedance_envs/GripperGrasp-v0"
    params = _diverging_params(env_id)
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", params=params, duration=0.05)
    venv.reset(seed=3)
    singles = [_make(env_id, params=params, duration=0.05) for _ in range(2)]
    for i, e in enumerate(singles):
        e.reset(seed=3 + i)
    done = np.zeros(2, bool)
    paid = np.zeros(2)
    for _ in range(100):
        _, rv, tv, _, _ = venv.step(np.zeros((2, 5), np.float32))
        for i, e in enumerate(singles):
            if not done[i]:
                _, r, term, trunc, _ = e.step(np.zeros(5, np.float32))
                assert rv[i] == pytest.approx(r, rel=1e-12, abs=1e-12) and tv[i] == term
                paid[i] += r
                done[i] = term or trunc
        if done.all():
            break
    assert done.all() and (paid < -100.0).all()


# --- the active RCC (Kazerooni 1988): RccContactEnv's docstring ---

CONTACT_OPTS = {"stiffness": 2.0e4, "wall_distance": 1.0e-3, "target_force": 1.3}


class _ContactReference:
    """The documented RccContact terms, from the measured normal force ``info["contact_force"]`` and the
    wall's force on the tool (``sim.env_force``, the contact law's output): separation = the wall force
    dropping to 0 after contact, contact = the force first past F*/2 with the wall pushing."""

    def __init__(self, env, target):
        self.env, self.F, self.N = env, target, env.n_steps
        self.prev, self.contact = 0.0, False

    def terms(self, info, diverged, truncated=False):
        if diverged:  # no force reading of a blown-up simulation: only the penalty (docstring)
            return {"reward_force": 0.0, "reward_chatter": 0.0, "reward_separation": 0.0, "reward_success": 0.0,
                    "reward_diverged": -10.0}
        fn, F, N = info["contact_force"], self.F, self.N
        f_wall = -self.env.sim.env_force[1]
        sep = 0.0
        if fn > 0.5 * F and f_wall > 0.0:
            self.contact = True
        elif self.contact and f_wall <= 0.0:
            self.contact, sep = False, -0.2
        out = {"reward_force": -min(abs(fn - F) / F, 2.0) / N,
               "reward_chatter": -0.5 * min(abs(fn - self.prev) / F, 2.0) / N,
               "reward_separation": sep, "reward_diverged": 0.0,
               # once, on the last step of a full-length episode that missed success
               "reward_success": -1.0 if truncated and not info["metrics"]["success"] else 0.0}
        self.prev = fn
        return out


def test_rcc_contact_reward_terms_follow_the_docstring():
    env = RccContactEnv(stability="report")
    env.reset(seed=0, options=CONTACT_OPTS)
    ref = _ContactReference(env, CONTACT_OPTS["target_force"])
    rng = np.random.default_rng(0)
    seps = 0
    for k in range(env.n_steps):
        if k == 150:  # pull the surface 3 mm away: the tool loses contact (random H beyond the bound may bounce too)
            env.wall.position += 3e-3
        a = env.h_to_action(2e-3, 0.0, 20.0) if k < 100 else rng.uniform(-1, 1, 3).astype(np.float32)
        _, r, term, trunc, info = env.step(a)
        expected = ref.terms(info, diverged=False, truncated=trunc)
        _assert_terms(info, r, expected, f"RccContact step {k}")
        seps += expected["reward_separation"] != 0.0
        if term or trunc:
            break
    assert trunc and not term and seps >= 1 and seps == info["metrics"]["separations"]
    # the force term's clip at 2 (the free approach has |Fn - F*|/F* = 1; a hard push exceeds 2)
    env.reset(seed=0, options={**CONTACT_OPTS, "target_force": 0.2})
    ref = _ContactReference(env, 0.2)
    clipped = 0
    for k in range(env.n_steps):
        _, r, term, trunc, info = env.step(env.h_to_action(0.0, 0.0, 200.0))
        _assert_terms(info, r, ref.terms(info, diverged=False, truncated=trunc), f"RccContact F*=0.2 step {k}")
        clipped += abs(info["contact_force"] - 0.2) / 0.2 > 2.0
        if term or trunc:
            break
    assert clipped > 10


def test_rcc_contact_divergence_is_penalized_and_terminates():
    # a wall of 1e7 N/m, 100x the top of the task's range, with H_n = H_N_MAX (stability="report" does not
    # project): the sampled contact loop is far past its bound (Sec. V) and the simulation blows up
    env = RccContactEnv(stability="report")
    env.reset(seed=0, options={**CONTACT_OPTS, "stiffness": 1e7, "wall_distance": 0.5e-3})
    ref = _ContactReference(env, CONTACT_OPTS["target_force"])
    a = env.h_to_action(H_N_MAX, 0.0, 200.0)
    for k in range(env.n_steps):
        obs, r, term, trunc, info = env.step(a)
        _assert_terms(info, r, ref.terms(info, bool(info["diverged"]), trunc), f"RccContact E=1e7 step {k}")
        if term or trunc:
            break
    assert term and not trunc and info["diverged"] and info["metrics"]["diverged"] and info["stability_violation"]
    assert r == -10.0 and np.all(np.isfinite(obs))


# --- RccDeburrEnv's docstring (kept in one function: the deburring process and reward may be revised) ---

# A short pass (~500 steps) with every term exercised: the paper-sized air motor never stalls on the device's
# forces (stalling it needs F_t = 21 N), so a spindle of 5e-4 N m stall torque (F_t = 0.17 N at the 3 mm wheel)
# stalls on the largest burr; a 0.3 N force limit puts the ~1-2 N cutting force past the clip at 5 and a
# 0.02 mm tolerance the over-cut past the surface clip at 5.
DEBURR = DeburrParams(pass_length=4e-3, spindle_stall_torque=5e-4, normal_force_limit=0.3, tolerance=2e-5)
BIG_BURR = {"burrs": [[1e-3, 1e-3, 2.5e-4]]}  # the largest burr of the distribution, 0.25 mm high


def test_rcc_deburr_reward_terms_follow_the_docstring():
    """reward = surface + stall + force + diverged; stall = -1 per stall, force = -min(max(Fn - F_lim, 0) /
    F_lim, 5) / N, the episode sum of surface = -mean over the edge's cells of min(|s| / tol, 5),
    diverged = -10 once (with termination)."""
    env = RccDeburrEnv(deburr_params=DEBURR)
    env.reset(seed=0, options=BIG_BURR)
    dp, N = env.dp, env.n_steps
    stalls_before, surface_sum, force_paid, stall_paid = 0, 0.0, 0.0, 0.0
    force_clipped = False
    while True:
        _, r, term, trunc, info = env.step(np.array([-1.0, -1.0, 1.0], np.float32))
        fn = env.sim.force_reading[1]
        force_clipped |= fn > 6.0 * dp.normal_force_limit
        stalls = env.process.stalls
        force = -min(max(fn - dp.normal_force_limit, 0.0) / dp.normal_force_limit, 5.0) / N
        assert info["reward_force"] == pytest.approx(force, rel=1e-9, abs=1e-15)
        assert info["reward_stall"] == -1.0 * (stalls - stalls_before)
        assert info["reward_diverged"] == 0.0
        assert r == pytest.approx(info["reward_surface"] + info["reward_stall"] + info["reward_force"]
                                  + info["reward_diverged"], rel=1e-12, abs=1e-15)
        stalls_before = stalls
        surface_sum += info["reward_surface"]
        force_paid += info["reward_force"]
        stall_paid += info["reward_stall"]
        if term or trunc:
            break
    assert term and info["metrics"]["completed"]
    assert stall_paid == -info["metrics"]["stalls"] <= -1 and force_paid < 0
    err = np.abs(env.process.surface_error())
    assert surface_sum == pytest.approx(-np.mean(np.minimum(err / dp.tolerance, 5.0)), rel=1e-9)
    assert (err / dp.tolerance > 5.0).any()  # the surface clip at 5 is exercised
    assert force_clipped  # and the force clip at 5 (Fn > 6 F_lim on some step)

    # divergence: motor 1 kicked to 1000 rad/s along the closed loop leaves the workspace within a step
    env.reset(seed=0, options=BIG_BURR)
    for _ in range(3):
        env.step(np.zeros(3, np.float32))
    env.sim.data.qvel[:] = 1e3 * driving_map(env.sim.model, env.sim.data)[:, 0]
    obs, r, term, trunc, info = env.step(np.zeros(3, np.float32))
    assert term and info["diverged"] and info["metrics"]["diverged"] and np.all(np.isfinite(obs))
    assert info["reward_diverged"] == -10.0
    assert r == pytest.approx(info["reward_surface"] + info["reward_stall"] + info["reward_force"] - 10.0)
