"""GripperParams.contact_events: the on/off events of the one-sided contacts (ball, gear teeth) located inside
the RK4 step (dynamics._rk4_contact_step). Off (the default) is the physics as it was, bit for bit; on, a damped
ball's touch-down is integrated and measured to the accuracy bound of the step rule; the LSODA reference
locates the ball contacts as events and samples the force just after each."""

from __future__ import annotations

import hashlib
import warnings

import gymnasium as gym
import numpy as np
import pytest

import impedance_envs  # noqa: F401
from impedance_envs.gripper import Ball, Gains, GripperParams
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.envs.step_accuracy import FORCE_BOUND, POSITION_BOUND, compare, refined_peak, replay
from impedance_envs.gripper.reference import simulate_lsoda

#: sha256 (first 16 hex digits) of the episodes of :func:`_episode_hash`, recorded with the code before the
#: option existed (main at 44acdd7): the default must reproduce them bit for bit.
MAIN_HASHES = {
    ("GripperGrasp-v0", False): "5a5fdf33d72ddbde",
    ("GripperGrasp-v0", True): "4164a2f8607376e5",
    ("GripperTransport-v0", False): "2d1d1babcf419c2b",
    ("GripperTransport-v0", True): "1d2cc13e656336ba",
    ("GripperPosition-v0", False): "55ed1d79bd3e3ee0",
    ("GripperPosition-v0", True): "83517b1cdb5cdb2a",
}


def _episode_hash(env_id: str, batched: bool, **kw) -> str:
    """Observations, rewards and flags of 600 random-action steps (one full episode of a single env; two
    batched rows through an autoreset), hashed."""
    h = hashlib.sha256()
    rng = np.random.default_rng(3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if batched:
            env = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kw)
            shape = (2, env.single_action_space.shape[0])
        else:
            env = gym.make(env_id, disable_env_checker=True, **kw)
            shape = env.action_space.shape
    o, _ = env.reset(seed=21)
    h.update(o.tobytes())
    for _ in range(600):
        o, r, te, tr, _ = env.step(rng.uniform(-1, 1, shape).astype(np.float32))
        h.update(np.asarray(o).tobytes())
        h.update(np.asarray(r, np.float64).tobytes())
        h.update(np.asarray([te, tr]).tobytes())
        if not batched and (te or tr):
            break
    return h.hexdigest()[:16]


@pytest.mark.parametrize("env_name, batched", sorted(MAIN_HASHES))
def test_default_is_the_physics_before_the_option_bit_for_bit(env_name, batched):
    assert GripperParams().contact_events is False
    # GripperPosition's terminal composite term came later (a reward change, not physics): off, the rest is as then
    kw = {"reward_weights": {"composite": 0.0}} if env_name == "GripperPosition-v0" else {}
    assert _episode_hash("impedance_envs/" + env_name, batched, **kw) == MAIN_HASHES[env_name, batched]


def test_option_on_changes_an_episode_and_single_equals_batched():
    env_id = "impedance_envs/GripperGrasp-v0"
    on = GripperParams(differentiator_tau=1e-4).replace(contact_events=True)
    from impedance_envs.gripper.envs import GripperGraspEnv
    assert GripperGraspEnv.default_params.replace(contact_events=True) == on  # the env's params with it on
    h_on = _episode_hash(env_id, False, params=on)
    assert h_on != MAIN_HASHES["GripperGrasp-v0", False]
    # a batch row and a single env run the same compiled step, with the option too
    n = 2
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", duration=0.05, params=on)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        singles = [gym.make(env_id, disable_env_checker=True, duration=0.05, params=on) for _ in range(n)]
    obs_v, _ = venv.reset(seed=4)
    obs_s = [e.reset(seed=4 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs_v, np.array(obs_s))
    rng = np.random.default_rng(5)
    for _ in range(40):
        act = rng.uniform(-1, 1, (n, venv.single_action_space.shape[0])).astype(np.float32)
        ov, rv, _, _, _ = venv.step(act)
        for i, e in enumerate(singles):
            o, r, _, _, _ = e.step(act[i])
            np.testing.assert_array_equal(ov[i], o)
            assert rv[i] == r


@pytest.mark.parametrize("bad", [1, 1.0, "yes", None])
def test_bad_option_value_names_the_field(bad):
    with pytest.raises(ValueError, match=r"GripperParams\.contact_events must be a bool"):
        GripperParams(contact_events=bad)
    with pytest.raises(ValueError, match=r"GripperParams\.contact_events must be a bool"):
        GripperParams().replace(contact_events=bad)


# The closing of Sec. IV's set-up (analog gains, fingers from fully open) onto a damped ball of the
# GripperGrasp-v0 corners (r = 0.5 cm, m = 50 g, k = 100 N/m, p = 100 N s/m, the first-impact force is almost
# all damper, p*v at touch-down), over the first impact; the env's per-period inputs, replayed like
# benchmarks/gripper_step_accuracy.py.
TOUCH_BALL = Ball(radius=0.005, mass=0.05, stiffness=1e2, damping=100.0, position=0.01)
TOUCH_PARAMS = GripperParams(differentiator_tau=1e-4)
TOUCH_GAINS = Gains(a=-0.11, b=14.95, c=500.0)
TOUCH_WINDOW = 0.04


@pytest.fixture(scope="module")
def touch_down():
    n = int(round(TOUCH_WINDOW / 1e-3))
    t = np.arange(n) * 1e-3
    U = np.zeros((n, 2))
    G = np.repeat(TOUCH_GAINS.quantized(TOUCH_PARAMS).to_array()[None], n, axis=0)
    x0 = dyn.initial_state(TOUCH_PARAMS, TOUCH_BALL)
    ref = simulate_lsoda(TOUCH_WINDOW, ball=TOUCH_BALL, params=TOUCH_PARAMS, rtol=1e-9, sample_interval=5e-6,
                         initial_state=x0, inputs=(t, U, G), event_samples=True)
    return x0, t, U, G, ref


#: The GripperGrasp-v0 corner (benchmarks/gripper_step_accuracy.py) where the option matters most at its step
#: rule (h_max = 20 us; 20 us for this soft ball): a light damped ball under the stiff extreme gains. Measured
#: (peak %, first impact %, positions um) off: 3.38 / 3.64 / 2.83; on: 0.13 / 0.08 / 2.63.
WORST_CORNER = dict(ball=dict(radius=0.025, mass=0.05, stiffness=1e2, damping=100.0,
                                   position=0.03175 - 0.025 - 1e-3),
                    target_force=1.25)


def test_option_on_meets_the_bound_at_the_worst_corner_and_off_does_not():
    from impedance_envs.gripper.envs import GripperGraspEnv
    from impedance_envs.gripper.envs.step_accuracy import record_inputs

    x0, p, t, U, G, params, ball, win = record_inputs(GripperGraspEnv, WORST_CORNER, "stiff", None)
    ref = simulate_lsoda(win, ball=ball, params=params, rtol=1e-9, sample_interval=5e-6, initial_state=x0,
                         inputs=(t, U, G), event_samples=True)
    err = {}
    for on in (False, True):
        pm = dyn.pack_params(params.replace(contact_events=on), ball)
        err[on] = compare(ref, replay(x0, pm, t, U, G, 2e-5, 1e-3))
    assert err[True]["fi_ref"] > 5.0  # the window holds the first impact
    assert err[True]["fi"] < FORCE_BOUND and err[True]["peak"] < FORCE_BOUND
    assert err[True]["pos"] < POSITION_BOUND
    # off, the step straddles the touch-down and its points miss the force just after it
    assert max(err[False]["fi"], err[False]["peak"]) > FORCE_BOUND


def test_reference_samples_the_force_just_after_touch_down(touch_down):
    """The LSODA reference restarts at each contact switch; with event_samples its record holds the force just
    after touch-down, the peak of a damped impact, equal to the fine fixed-step run's (events located, 1 us);
    the regular 5 us samples alone miss it."""
    x0, t, U, G, ref = touch_down
    p = dyn.pack_params(TOUCH_PARAMS.replace(contact_events=True), TOUCH_BALL)
    fine = replay(x0, p, t, U, G, 1e-6, 1e-3)
    f = ref.contact_force.max(axis=1)
    assert f.max() == pytest.approx(fine[3], rel=1e-5)
    on_grid = np.isclose(ref.time / 5e-6, np.round(ref.time / 5e-6), rtol=0, atol=1e-6)
    assert (fine[3] - f[on_grid].max()) / fine[3] > 1e-3  # 0.17 % here
    # no parabola through the jump: the refined peak of the record is its largest sample
    assert refined_peak(f, ref.time) == f.max()
