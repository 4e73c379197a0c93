"""The gripper environments of issue 3: action map, quantization, reset options, metrics against simulate(),
single vs batched, the SB3 adapter, period checks, physics-step accuracy, baselines, rendering."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

from conftest import requires_gl

import impedance_envs  # noqa: F401
from impedance_envs.baselines import AnalogBaseline, NaiveBaseline
from impedance_envs.gripper import Ball, Gains, GripperParams, simulate
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.control import CloseToForce
from impedance_envs.gripper.envs import (GripperGraspEnv, GripperPositionEnv, GripperSB3VecEnv,
                                         GripperTransportEnv, make_sb3_vec_env)
from impedance_envs.gripper.envs.base import acceleration_gain_limit, contact_frequency, physics_step_for
from impedance_envs.gripper.envs.transport import held_state
from impedance_envs.gripper.metrics import first_impact
from impedance_envs.gripper.reference import simulate_lsoda

GRIPPER_IDS = ["impedance_envs/GripperGrasp-v0", "impedance_envs/GripperTransport-v0",
               "impedance_envs/GripperPosition-v0"]
FIG5_BALL = dict(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)


def _make(env_id, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, disable_env_checker=True, **kw)


def test_zero_residual_action_applies_the_baseline_schedule():
    env = GripperGraspEnv()
    env.reset(seed=0)
    core = env.core
    for _ in range(80):
        base = core.BASE[0].copy()
        env.step(np.zeros(5, np.float32))
        np.testing.assert_array_equal(core.APPLIED[0], base)


def test_residual_map_multiplies_b_c_and_clips_to_hardware_ranges():
    env = GripperGraspEnv()
    env.reset(seed=0)
    core = env.core
    base = core.BASE[0].copy()
    # (a, b, c, e, f): c x 8**0.5, b / 8, a + 0.11 (clipped to 0), f + f_max, e unchanged
    env.step(np.array([1.0, -1.0, 0.5, 0.0, 1.0], np.float32))
    g = dict(zip("abcdef", core.APPLIED[0, 2:], strict=False))
    assert g["c"] == pytest.approx(base[4] * 8 ** 0.5, rel=1e-12)
    assert g["b"] == pytest.approx(base[3] / 8, rel=1e-12)
    assert g["a"] == 0.0
    assert g["f"] == pytest.approx(min(base[7] + 2000.0, 2000.0))
    assert g["e"] == base[6]


def test_absolute_map_roundtrips_gains_and_commands():
    env = GripperGraspEnv(action_mode="absolute", control_reference=True)
    env.reset(seed=0)
    assert env.core.action_names == ("a", "b", "c", "e", "f", "u1", "u2")
    want = Gains(a=-0.05, b=14.95, c=500.0, e=3.0, f=-100.0)
    env.step(env.encode_action((-0.004, 0.006), want))
    got = env.core.APPLIED[0]
    np.testing.assert_allclose(got[2:], want.to_array(), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(got[:2], (-0.004, 0.006), atol=1e-8)
    # the extremes of the absolute map are the hardware ranges (Sec. II: 8-bit MDAC full scales)
    env.step(np.ones(7, np.float32))
    p = env.params
    np.testing.assert_allclose(env.core.APPLIED[0, [3, 4, 6, 7]],
                               [p.max_velocity_gain, p.max_position_gain, p.max_cm_velocity_gain,
                                p.max_cm_position_gain], rtol=1e-12)
    assert env.core.APPLIED[0, 2] == 0.0 and env.core.APPLIED[0, 1] == pytest.approx(p.finger_limits[1][1])


def test_acceleration_gain_limit_is_the_papers_value_and_scales_with_mass():
    assert acceleration_gain_limit(GripperParams()) == pytest.approx(-0.11)
    hw = GripperParams.hardware()
    # same fraction (3 %) of the effective mass left: M + m/rg^2 + a Km/rg
    left = (hw.effective_mass + acceleration_gain_limit(hw) * hw.force_per_amp) / hw.effective_mass
    d = GripperParams()
    assert left == pytest.approx((d.effective_mass - 0.11 * d.force_per_amp) / d.effective_mass, rel=1e-9)
    assert 0.02 < left < 0.05  # "about 5 percent" (Sec. IV)


def test_hardware_quantization_matches_params_grids():
    env = GripperGraspEnv(hardware=True, action_mode="absolute", control_reference=True)
    env.reset(seed=0)
    p = env.params
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.uniform(-1, 1, 7).astype(np.float32)
        a[3] = a[4] = 0.9  # large b, c so that e >= -b/2, f >= -c/2 do not clip
        env.step(a)
        got = env.core.APPLIED[0]
        g = Gains(*got[2:])
        np.testing.assert_allclose(got[2:], g.quantized(p).to_array(), rtol=0, atol=1e-9)
        np.testing.assert_allclose(got[:2], p.quantize_command(got[:2]), rtol=0, atol=1e-12)
    # the 8-bit grid of c: ~90 N/m steps (Sec. II)
    assert p.max_position_gain / 255 * p.force_per_amp == pytest.approx(90.2, abs=0.5)


@pytest.mark.parametrize("env_id", GRIPPER_IDS)
def test_period_must_be_an_integer_multiple_of_the_physics_step(env_id):
    with pytest.raises(ValueError, match="period"):
        _make(env_id, period=1.5e-5, physics_step=2e-5)
    with pytest.raises(ValueError, match="period"):
        _make(env_id, period=1e-3, physics_step=3e-5)
    with pytest.raises(ValueError, match="physics_step"):
        _make(env_id, physics_step="fast")
    env = _make(env_id, period=2e-3, duration=0.02, physics_step=2e-5)
    env.reset(seed=0)
    assert env.unwrapped.core.nsub == 100
    env = _make(env_id, period=2e-3, duration=0.02)  # per-object rule: an integer number of steps per period
    env.reset(seed=0)
    core = env.unwrapped.core
    assert core.nsub * core.h == pytest.approx(2e-3, rel=1e-12) and core.h <= 5e-5


def test_per_object_physics_step_rule():
    """h = min(50 us, 0.1/omega_contact) per episode, omega_contact^2 = k (1/M_a + 2/m_ball) with the finger's
    apparent mass at the strongest acceleration feedback (3 % of 0.62 kg): soft objects and free motion at
    50 us (20 steps per 1 ms period), the stiffest light ball of GripperGrasp-v0 (1e6 N/m, 50 g) at 99 steps."""
    p = GripperParams(differentiator_tau=1e-4)
    m_a = p.effective_mass + acceleration_gain_limit(p) * p.force_per_amp
    assert m_a == pytest.approx(0.03 * p.effective_mass, rel=0.05)
    assert contact_frequency(p, 1e6, 0.05) == pytest.approx(math.sqrt(1e6 * (1 / m_a + 2 / 0.05)))
    cases = {(1e2, 1.0): 20, (1e4, 0.5): 20, (1e5, 1.0): 25, (1e6, 1.0): 77, (1e6, 0.05): 99}
    for (k, m), n in cases.items():
        assert round(1e-3 / physics_step_for(p, Ball(stiffness=k, mass=m), 1e-3)) == n, (k, m)
    assert physics_step_for(p, None, 1e-3) == 5e-5
    assert physics_step_for(p, Ball(stiffness=1e9, mass=0.01), 1e-3) == 5e-6  # floor
    # digital control at 10 kHz: a multiple of the 10 samples per period
    assert round(1e-3 / physics_step_for(p.replace(control_sample_rate=1e4), Ball(stiffness=1e5, mass=1.0),
                                         1e-3)) == 30
    env = GripperGraspEnv()
    for k, n in ((1e2, 20), (1e6, 99)):
        env.reset(seed=0, options={"ball": dict(radius=0.005, mass=0.05, stiffness=k, damping=1.0),
                                   "target_force": 2.0})
        assert env.core.nsub == n


@pytest.mark.parametrize("env_id", GRIPPER_IDS)
def test_bad_arguments_raise_value_errors_naming_them(env_id):
    for kw, name in ((dict(colour=1), "colour"), (dict(action_mode="relative"), "action_mode"),
                     (dict(residual_scale=0.5), "residual_scale"), (dict(duration=-1.0), "duration"),
                     (dict(reward_weights={"speed": 1.0}), "speed"), (dict(params=3), "params")):
        with pytest.raises(ValueError, match=name):
            _make(env_id, **kw)


def test_reset_options_fix_object_and_target():
    env = GripperGraspEnv()
    runs = []
    for seed in (1, 2):
        obs, _ = env.reset(seed=seed, options={"ball": FIG5_BALL, "target_force": 7.5})
        assert env.episode["ball"] == Ball(**FIG5_BALL)
        assert obs[18] == pytest.approx(7.5 / 20.0)
        runs.append([env.step(np.zeros(5, np.float32))[0] for _ in range(30)])
    np.testing.assert_array_equal(runs[0], runs[1])
    env.reset(seed=3, options={"ball": {"stiffness": 5e3}})
    assert env.episode["ball"].stiffness == 5e3 and env.episode["ball"].radius != 0.01
    with pytest.raises(ValueError, match="mass"):
        env.reset(options={"ball": {"mass": -1.0}})
    with pytest.raises(ValueError, match="colour"):
        env.reset(options={"colour": 1})


def _position_rollout(env, seed, options=None, steps=40):
    obs, _ = env.reset(seed=seed, options=options)
    rows = [obs] + [env.step(np.zeros(5, np.float32))[0] for _ in range(steps)]
    return np.array(rows), np.array(env.unwrapped.core.TASK[0, :2]), env.unwrapped.core.NOISE_EP[0].copy()


def test_noise_seed_keeps_the_object_and_redraws_only_the_sensor_noise():
    """``options={"noise_seed": k}``: the start and targets of the reset seed, another noise sequence (the same
    for the same k), the reset seed's random stream afterwards as without the option; per row in the vector
    env; no effect without sensor noise; bad values name the option."""
    env = _make("impedance_envs/GripperPosition-v0")
    assert env.unwrapped.sensor_noise and "noise_seed" in env.unwrapped.reset_option_keys
    obs0, task0, noise0 = _position_rollout(env, 3)
    obs7, task7, noise7 = _position_rollout(env, 3, {"noise_seed": 7})
    again, _, noise7b = _position_rollout(env, 3, {"noise_seed": 7})
    _, _, noise8 = _position_rollout(env, 3, {"noise_seed": 8})
    np.testing.assert_array_equal(task0, task7)
    np.testing.assert_array_equal(obs0[0, 18:20], obs7[0, 18:20])  # the observed targets
    np.testing.assert_array_equal(again, obs7)
    np.testing.assert_array_equal(noise7, noise7b)
    assert not np.array_equal(noise0, noise7) and not np.array_equal(noise7, noise8)
    # the measured positions differ by the noise only: its rms is 1.3 um at 90 dB (GripperParams.sensor_noise_rms)
    sigma = env.unwrapped.core.params.sensor_noise_rms
    assert sigma == pytest.approx(0.038 / (2 * math.sqrt(2)) * 10 ** (-90 / 20), rel=0.01)
    assert 0 < np.abs(obs0[1:, :2] - obs7[1:, :2]).max() * 0.03175 < 10 * sigma
    assert np.std(noise7) == pytest.approx(sigma, rel=0.1)
    # the option does not consume the reset seed's stream: the next episode (autoreset) is the same
    vec = gym.make_vec("impedance_envs/GripperPosition-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       duration=0.003)
    firsts = []
    for opts in (None, {"noise_seed": [7, 8]}):
        vec.reset(seed=[3, 3], options=opts)
        if opts:  # row i took noise seed i's entry, as the single env does
            short = _make("impedance_envs/GripperPosition-v0", duration=0.003)
            short.reset(seed=3, options={"noise_seed": 8})
            np.testing.assert_array_equal(vec.unwrapped.core.NOISE_EP[1], short.unwrapped.core.NOISE_EP[0])
        for _ in range(4):  # 3 steps end the episode; the 4th is the NEXT_STEP reset
            vec.step(np.zeros((2, 5), np.float32))
        firsts.append(vec.unwrapped.core.TASK[:, :2].copy())
    np.testing.assert_array_equal(firsts[0], firsts[1])
    with pytest.raises(ValueError, match="2 entries"):
        vec.reset(seed=0, options={"noise_seed": [1, 2, 3]})
    for bad in (-1, True, 1.5, "3"):
        with pytest.raises(ValueError, match=r"options\['noise_seed'\]"):
            env.reset(seed=0, options={"noise_seed": bad})
    grasp = _make("impedance_envs/GripperGrasp-v0")
    assert not grasp.unwrapped.sensor_noise
    runs = []
    for opts in (None, {"noise_seed": 5}):
        grasp.reset(seed=1, options=opts)
        runs.append([grasp.step(np.zeros(5, np.float32))[0] for _ in range(20)])
    np.testing.assert_array_equal(runs[0], runs[1])


def test_sb3_adapter_passes_set_options_with_a_noise_seed_per_env():
    venv = make_sb3_vec_env("impedance_envs/GripperPosition-v0", n_envs=2, seed=0, duration=0.003)
    venv.seed(3)
    venv.set_options([{"noise_seed": 7}, {"noise_seed": 8}])
    venv.reset()
    core = venv.venv.unwrapped.core
    single = _make("impedance_envs/GripperPosition-v0", duration=0.003)
    for i, k in enumerate((7, 8)):
        single.reset(seed=3 + i, options={"noise_seed": k})
        np.testing.assert_array_equal(core.NOISE_EP[i], single.unwrapped.core.NOISE_EP[0])
    venv.seed(3)
    venv.reset()  # the options were for one reset (SB3's semantics)
    single.reset(seed=3)
    np.testing.assert_array_equal(core.NOISE_EP[0], single.unwrapped.core.NOISE_EP[0])
    venv.set_options([{"noise_seed": 1, "target": (-0.01, 0.01)}, {"noise_seed": 2, "target": (-0.02, 0.02)}])
    with pytest.raises(ValueError, match="'target' differs"):
        venv.reset()
    venv.set_options([{"noise_seed": 1}, {}])
    with pytest.raises(ValueError, match="same keys"):
        venv.reset()


def test_sb3_adapter_seeds_each_env_from_a_list():
    """``seed([s_0, s_1])``: env i meets the object of reset seed s_i (as a single env reset with it); a list of
    the wrong length or with a non-integer is refused, naming what it needs."""
    venv = make_sb3_vec_env("impedance_envs/GripperGrasp-v0", n_envs=2, seed=0, duration=0.003)
    assert venv.seed([11, 5]) == [11, 5]
    venv.reset()
    single = _make("impedance_envs/GripperGrasp-v0", duration=0.003)
    for i, s in enumerate((11, 5)):
        single.reset(seed=s)
        for table in ("TASK", "BALL_PARAMS"):  # the target force, the ball
            np.testing.assert_array_equal(getattr(venv.venv.unwrapped.core, table)[i],
                                          getattr(single.unwrapped.core, table)[0])
    for bad in ([1], [1, 2.5], [1, -1], [True, 2]):
        with pytest.raises(ValueError, match="list of 2 integers >= 0 .one per env."):
            venv.seed(bad)


def test_sampled_objects_cover_the_issue_ranges():
    env = GripperGraspEnv()
    balls = []
    for s in range(300):
        env.reset(seed=s)
        balls.append(env.episode["ball"])
    r = np.array([b.radius for b in balls])
    k = np.log10([b.stiffness for b in balls])
    p = np.log10([b.damping for b in balls])
    assert 0.005 <= r.min() < 0.007 and 0.023 < r.max() <= 0.025
    assert 2.0 <= k.min() < 2.3 and 5.7 < k.max() <= 6.0
    assert -2.0 <= p.min() < -1.7 and 1.7 < p.max() <= 2.0


def test_grasp_metrics_match_simulate_with_the_same_schedule():
    """The env's analog baseline is CloseToForce: simulate(..., supervisor=CloseToForce) with the same step gives
    the same trajectory, so the metrics must equal Trajectory/first_impact values."""
    env = GripperGraspEnv(duration=0.3, physics_step=2e-5)
    obs, _ = env.reset(seed=0, options={"ball": FIG5_BALL, "target_force": 10.0})
    policy = AnalogBaseline(env)
    while True:
        obs, r, term, trunc, info = env.step(policy.predict(obs)[0])
        if term or trunc:
            break
    m = info["metrics"]
    p = env.params
    sup = CloseToForce(grip_force=10.0, acceleration_gain=acceleration_gain_limit(p), params=p, period=1e-3)
    tr = simulate(0.3, ball=Ball(**FIG5_BALL), params=p, supervisor=sup, step=2e-5, sample_interval=2e-5)
    fi = first_impact(tr.time, tr.contact_force)
    assert m["first_impact_force"] == pytest.approx(fi.peak, rel=1e-6)
    assert m["first_impact_time"] == pytest.approx(fi.time, abs=1e-9)
    assert m["peak_force"] == pytest.approx(tr.contact_force.max(), rel=1e-3)
    np.testing.assert_allclose(env.core.X[0, [0, 4, 8]], tr.state[-1, [0, 4, 8]], atol=1e-9)
    assert m["target_force"] == 10.0
    # Fig. 5b / Fig. 8: 50 ms exponential closing with acceleration feedback, first impact near the static grip
    assert 5.0 < m["first_impact_force"] < 20.0
    assert m["centering_error"] < 1e-3
    assert not m["diverged"]


@pytest.mark.parametrize("env_id", GRIPPER_IDS)
def test_analog_baseline_is_the_same_in_residual_and_absolute_mode(env_id):
    finals = []
    for mode in ("residual", "absolute"):
        env = _make(env_id, action_mode=mode, duration=0.1)
        obs, _ = env.reset(seed=7)
        policy = AnalogBaseline(env)
        while True:
            obs, r, term, trunc, info = env.step(policy.predict(obs)[0])
            if term or trunc:
                break
        finals.append((obs, info["metrics"]))
    # absolute actions pass through float32: gains agree to ~1e-7 relative; the drivers' slew switches (App. B
    # current device) amplify that to 5e-3 on the transport's centring error (measured). The acceleration
    # estimates (4, 5: the second derivative of the measured positions through the 100 us RC networks) amplify
    # it most: 0.4 m/s^2 (4e-3 of the 100 m/s^2 scale) on Position's 90 dB noisy sensor (measured)
    acc = [4, 5]
    rest = [i for i in range(finals[0][0].shape[0]) if i not in acc]
    np.testing.assert_allclose(finals[0][0][rest], finals[1][0][rest], rtol=2e-3, atol=2e-3)
    np.testing.assert_allclose(finals[0][0][acc], finals[1][0][acc], atol=1e-2)
    for key, v in finals[0][1].items():
        if isinstance(v, float) and math.isfinite(v):
            assert finals[1][1][key] == pytest.approx(v, rel=1e-2, abs=1e-6), key


def test_papers_acceleration_gain_is_at_the_stability_edge_of_the_model():
    """a = -0.11 leaves 3 % of the finger mass and, with the envs' 100 us differentiators, the Fig. 5 ball's grip
    is linearly unstable (critical a -0.107 at 1e4 N/m, linearize.stability_map): the analog baseline
    limit-cycles while holding (gear chatter, grip force beyond +-5 %); a = -0.105 (4.7 % left) holds steadily.
    Measured (App. B current device, per-object step): chatter 355 vs 18 /s, grip error 12 % vs 1.7 % at 10 N."""
    out = {}
    for a in (-0.11, -0.105):
        env = GripperGraspEnv(baseline_acceleration_gain=a)
        env.reset(seed=0, options={"ball": FIG5_BALL, "target_force": 10.0})
        while True:
            *_, term, trunc, info = env.step(np.zeros(5, np.float32))
            if term or trunc:
                break
        out[a] = info["metrics"]
    assert out[-0.11]["chatter"] > 10 * out[-0.105]["chatter"]
    assert out[-0.11]["grip_force_error_relative"] > 0.05 > out[-0.105]["grip_force_error_relative"]


def test_naive_baseline_has_the_larger_first_impact():
    """Brown Fig. 5a vs Fig. 8: a step input without acceleration feedback hits several times harder than the
    50 ms exponential closing with a = -0.11."""
    results = {}
    for name, cls in (("naive", NaiveBaseline), ("analog", AnalogBaseline)):
        env = GripperGraspEnv(duration=0.15, action_mode="absolute", control_reference=True)
        obs, _ = env.reset(seed=0, options={"ball": FIG5_BALL, "target_force": 10.0})
        pol = cls(env)
        while True:
            obs, r, term, trunc, info = env.step(pol.predict(obs)[0])
            if term or trunc:
                break
        results[name] = info["metrics"]["first_impact_force"]
    assert results["naive"] > 2.0 * results["analog"]
    # Fig. 5a's first impact with the 100 us differentiators: the issue's 36.8 N at 10 us, within 15 %
    assert results["naive"] == pytest.approx(36.8, rel=0.15)
    with pytest.raises(ValueError, match="absolute"):
        NaiveBaseline(GripperGraspEnv())


#: Corners of the object distributions (benchmarks/gripper_step_accuracy.py has them all) where the per-object
#: step is closest to the bound, and the Fig. 5 ball; measured (peak %, first impact %, positions um) at the
#: env's step (rule) against LSODA at rtol 1e-9, open-loop replay of the env's applied inputs.
STEP_CORNERS = {
    # stiffest light ball, analog baseline (rule: 10.1 us): 0.41 / 0.41 / 35
    "grasp_stiff_light": (GripperGraspEnv, dict(ball=dict(radius=0.005, mass=0.05, stiffness=1e6, damping=0.01,
                                                          position=0.01), target_force=2.0), "baseline", None),
    # stiffest heavy damped ball, extreme gains (13 us): 0.16 / 0.16 / 17
    "grasp_stiff_heavy": (GripperGraspEnv, dict(ball=dict(radius=0.005, mass=1.0, stiffness=1e6, damping=100.0,
                                                          position=0.01), target_force=20.0), "stiff", None),
    # softest light ball (50 us): 0.02 / 0.02 / 8.3
    "grasp_soft_light": (GripperGraspEnv, dict(ball=dict(radius=0.005, mass=0.05, stiffness=1e2, damping=0.01,
                                                         position=0.01), target_force=0.25), "baseline", None),
    # Fig. 5 ball (50 us)
    "grasp_fig5": (GripperGraspEnv, dict(ball=FIG5_BALL, target_force=10.0), "baseline", None),
    # held stiff light ball in the strongest, fastest arm shake (10.1 us): 0.15 / 0.01 / 2.2
    "transport_stiff_light": (GripperTransportEnv, dict(ball=dict(radius=0.005, mass=0.05, stiffness=1e6,
                                                                  damping=100.0, position=0.0),
                                                        target_force=2.0, acceleration=20.0, frequency=20.0),
                              "baseline", 0.02),
    # full-travel step at the largest gains, drivers saturated (10 us): positions 34 um
    "position_full_travel": (GripperPositionEnv, dict(start=(-0.005, 0.005), target=(-0.03175, 0.03175)), "stiff",
                             0.1),
}


@pytest.mark.parametrize("case", sorted(STEP_CORNERS))
def test_physics_step_accuracy_against_lsoda(case):
    """The envs' per-object step (base.physics_step_for) against LSODA (rtol 1e-9) on the same inputs, from the
    start to 20 ms after the first impact: peak and first-impact contact force within 0.5 % and finger and ball
    positions within 50 um (the bound the step rule is chosen for, README). With a = -0.11 the stiff grips are
    linearly unstable; the short window keeps the comparison an integration-error measurement."""
    from impedance_envs.gripper.envs.step_accuracy import compare, record_inputs, replay

    cls, opts, action, window = STEP_CORNERS[case]
    x0, p, t, U, G, params, ball, win = record_inputs(cls, opts, action, window)
    h = physics_step_for(params, ball, 1e-3, max_step=cls.task_class.max_physics_step)
    env = cls(params=params.replace(arm_acceleration=0.0, arm_frequency=1.0))
    env.reset(seed=0, options=opts)
    assert env.core.h == h  # the env picks the rule's step for this object
    ref = simulate_lsoda(win, ball=ball, params=params, rtol=1e-9, sample_interval=5e-6, initial_state=x0,
                         inputs=(t, U, G))
    c = compare(ref, replay(x0, p, t, U, G, h, 1e-3))
    assert c["pos"] < 5e-5
    if ball is not None:
        assert c["peak"] < 5e-3 and c["fi"] < 5e-3
        assert c["peak_ref"] > 0.2  # the window holds the contact


def test_transport_starts_in_static_equilibrium():
    p = GripperParams(differentiator_tau=1e-4)
    ball = Ball(radius=0.015, mass=0.3, stiffness=2e4, damping=1.0, position=0.0)
    x, (u1, u2) = held_state(p, ball, 8.0, 500.0)
    pk = dyn.pack_params(p, ball)
    g = Gains(b=3.7, c=500.0, e=5.0, f=500.0).to_array()
    dx = np.empty(dyn.N_STATE)
    dyn.derivative(0.0, x, u1, u2, 0.0, 0.0, 0.0, 0.0, 0, g, pk, dx)
    out = np.empty(dyn.N_OUT)
    dyn.readout(0.0, x, u1, u2, 0.0, 0.0, 0.0, 0.0, 0, g, pk, np.empty(dyn.N_STATE), out)
    assert out[dyn.O_FL] == pytest.approx(8.0) and out[dyn.O_FR] == pytest.approx(8.0)
    assert np.abs(dx[[1, 3, 5, 7, 9]]).max() < 1e-6  # accelerations
    assert np.abs(dx[16:]).max() < 1e-6  # currents


def test_transport_disturbance_moves_the_object_and_common_mode_stiffness_reduces_it():
    def rms(**kw):
        env = GripperTransportEnv(duration=0.2)
        env.reset(seed=0, options={"ball": dict(FIG5_BALL, position=0.0), "target_force": 15.0,
                                   "acceleration": 10.0, "frequency": 5.0})
        a = np.zeros(5, np.float32)
        for j, v in kw.items():
            a["abcef".index(j)] = v
        while True:
            *_, term, trunc, info = env.step(a)
            if term or trunc:
                return info["metrics"]
    base = rms()
    soft = rms(f=-1.0, e=-1.0)  # f -> f - f_max (clipped at -c/2): no common-mode stiffness
    assert base["centering_error"] > 1e-5
    assert soft["centering_error"] > 2.0 * base["centering_error"]


def test_position_baseline_reaches_target_and_chatters_less_than_constant_high_gain():
    """Sec. V: with 90 dB sensor noise, keeping the critical velocity gain of c = 2000 A/m makes the gears
    chatter; lowering it after 50 ms ("move finger") reduces the chatter."""
    out = {}
    for name, cls in (("analog", AnalogBaseline), ("naive", NaiveBaseline)):
        env = GripperPositionEnv(action_mode="absolute", control_reference=True)
        obs, _ = env.reset(seed=0, options={"start": (-0.03, 0.03), "target": (-0.01, 0.01)})
        pol = cls(env)
        while True:
            obs, r, term, trunc, info = env.step(pol.predict(obs)[0])
            if term or trunc:
                break
        out[name] = info["metrics"]
    assert out["analog"]["settle_time"] < 0.1
    assert out["analog"]["final_position_error"] < 1e-4
    assert out["analog"]["chatter"] < out["naive"]["chatter"]


@pytest.mark.parametrize("env_id", GRIPPER_IDS)
def test_single_and_batched_rollouts_are_identical(env_id):
    n = 3
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", duration=0.012)
    singles = [_make(env_id, duration=0.012) for _ in range(n)]
    obs_v, _ = venv.reset(seed=10)
    obs_s = [e.reset(seed=10 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs_v, np.array(obs_s))
    rng = np.random.default_rng(0)
    pending = [False] * n
    resets = 0
    for _ in range(30):  # crosses two episode ends (12 steps each): NEXT_STEP autoreset
        act = rng.uniform(-1, 1, (n, venv.single_action_space.shape[0])).astype(np.float32)
        ov, rv, tv, trv, info = venv.step(act)
        for i, e in enumerate(singles):
            if pending[i]:
                (o, si), r, te, tr = e.reset(), 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, si = e.step(act[i])
            pending[i] = te or tr
            np.testing.assert_array_equal(ov[i], o)
            assert rv[i] == pytest.approx(r, rel=1e-12, abs=1e-15)
            assert (tv[i], trv[i]) == (te, tr)
            # the privileged state of the returned observation, also on a reset row (its new episode's)
            vp, sp = info["privileged"], si["privileged"]
            assert tuple(vp["contact_force"][i]) == sp["contact_force"]
            assert tuple(vp["finger_position"][i]) == sp["finger_position"]
            assert (vp["ball_position"][i], vp["ball_velocity"][i]) == (sp["ball_position"], sp["ball_velocity"])
            if sp["ball"] is not None:
                assert {k: vp["ball"][k][i] for k in vp["ball"]} == {k: sp["ball"][k] for k in vp["ball"]}
    assert resets == 2 * n


@pytest.mark.parametrize("env_id", GRIPPER_IDS)
def test_step_infos_are_the_state_and_never_change_afterwards(env_id):
    """The single env's info["privileged"] and ``terminated`` and the batched env's privileged arrays (read from the
    INFO block the kernel fills) are exactly the state they report: contact forces (OUT), finger and ball positions
    and velocity (X), divergence (TASK), ball parameters (P), across autoresets and divergences (a 0.25 ms step
    diverges within a few dozen steps); an observation or info returned is never changed by a later step."""
    from copy import deepcopy

    from impedance_envs.gripper.layout import S, T

    n = 3
    kw = dict(physics_step=2.5e-4, duration=0.04)
    env = _make(env_id, **kw)
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    core, vcore = env.unwrapped.core, venv.unwrapped.core
    env.reset(seed=4)
    venv.reset(seed=4)
    rng = np.random.default_rng(1)
    kept, diverged = [], 0
    for _ in range(120):
        act = rng.uniform(-1.2, 1.2, (n, venv.single_action_space.shape[0])).astype(np.float32)
        obs, _, term, trunc, info = env.step(act[0])
        p, x, out = info["privileged"], core.X[0], core.OUT[0]
        assert p["contact_force"] == (out[dyn.O_FL], out[dyn.O_FR])
        assert p["finger_position"] == (x[S.X1], x[S.X2])
        assert (p["ball_position"], p["ball_velocity"]) == (x[S.XB], x[S.VB])
        assert term == (core.TASK[0, T.DIVERGED] > 0) and type(term) is bool and type(trunc) is bool
        kept.append((obs, obs.copy(), info, deepcopy(info)))
        diverged += term
        if term or trunc:
            info = env.reset()[1]
            assert info["privileged"]["finger_position"] == (core.X[0, S.X1], core.X[0, S.X2])
        stepped = slice(None)  # every row, also those reset by this step (NEXT_STEP): their new episode's state
        vobs, _, vterm, vtrunc, vinfo = venv.step(act)
        vp = vinfo["privileged"]
        np.testing.assert_array_equal(vp["contact_force"][stepped], vcore.OUT[stepped][:, [dyn.O_FL, dyn.O_FR]])
        np.testing.assert_array_equal(vp["finger_position"][stepped], vcore.X[stepped][:, [S.X1, S.X2]])
        np.testing.assert_array_equal(vp["ball_position"][stepped], vcore.X[stepped, S.XB])
        np.testing.assert_array_equal(vp["ball_velocity"][stepped], vcore.X[stepped, S.VB])
        np.testing.assert_array_equal(vterm[stepped], vcore.TASK[stepped, T.DIVERGED] > 0)
        ball = vcore.P[:, dyn.P_BALL] > 0
        for key, col in zip(("radius", "mass", "stiffness", "damping"), (dyn.P_R, dyn.P_M3, dyn.P_K3, dyn.P_P3),
                            strict=True):
            np.testing.assert_array_equal(vp["ball"][key][stepped], np.where(ball, vcore.P[:, col], np.nan)[stepped])
        kept.append((vobs, vobs.copy(), vinfo, deepcopy(vinfo)))
        diverged += vterm.sum()
    assert diverged >= 2
    for o, o0, info, info0 in kept:
        np.testing.assert_array_equal(o, o0)
        np.testing.assert_equal(info, info0)


def test_check_action_of_a_large_batch():
    """The fast path of a batch larger than 16 entries (numpy's min/max) is as strict as the small one: a NaN or an
    infinite entry raises naming its row and index, an out-of-box one is clipped, an in-box one passes unchanged."""
    from impedance_envs._validation import check_action

    a = np.zeros((64, 5), dtype=np.float32)
    assert check_action(a, (64, 5), name="actions") is a
    for bad in (np.nan, np.inf, -np.inf):
        b = a.copy()
        b[37, 3] = bad
        with pytest.raises(ValueError, match=rf"actions\[37, 3\] \(env 37, index 3, 'e'\) is {bad}"):
            check_action(b, (64, 5), name="actions", labels=("a", "b", "c", "e", "f"))
    b = a.copy()
    b[5, 0], b[6, 1] = 3.0, -1e30
    c = check_action(b, (64, 5), name="actions")
    assert c.dtype == np.float64 and c[5, 0] == 1.0 and c[6, 1] == -1.0 and np.count_nonzero(c) == 2


def test_vector_env_reports_metrics_and_reward_terms():
    venv = gym.make_vec("impedance_envs/GripperGrasp-v0", num_envs=4, vectorization_mode="vector_entry_point",
                        duration=0.01)
    venv.reset(seed=0)
    for _ in range(10):
        _, r, term, trunc, info = venv.step(np.zeros((4, 5), np.float32))
    assert trunc.all()
    # each term of row i is the single env's (seed i), whose terms tests/test_reward_formulas.py checks
    singles = [_make("impedance_envs/GripperGrasp-v0", duration=0.01) for _ in range(4)]
    for i, env in enumerate(singles):
        env.reset(seed=i)
        for _ in range(10):
            _, ri, _, _, info_i = env.step(np.zeros(5, np.float32))
        assert r[i] == pytest.approx(ri, rel=1e-12)
        for key in ("reward_force", "reward_impact", "reward_centering", "reward_chatter", "reward_diverged"):
            assert info[key][i] == pytest.approx(info_i[key], rel=1e-12, abs=1e-15), key
    assert info["_metrics"].all() and np.isfinite(info["metrics"]["peak_force"]).all()
    priv = info["privileged"]
    assert priv["contact_force"].shape == (4, 2) and (priv["ball"]["radius"] >= 0.005).all()


def test_sb3_vec_env_adapter_trains_and_evaluates():
    from stable_baselines3 import PPO
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import VecEnv

    venv = make_sb3_vec_env("impedance_envs/GripperGrasp-v0", n_envs=4, seed=0, duration=0.02)
    assert isinstance(venv, VecEnv) and isinstance(venv, GripperSB3VecEnv)
    obs = venv.reset()
    assert obs.shape == (4, 20)
    for _ in range(20):
        obs, rew, done, infos = venv.step(np.zeros((4, 5), np.float32))
    assert done.all()
    assert all("terminal_observation" in i and i["TimeLimit.truncated"] and "metrics" in i for i in infos)
    assert all(i["terminal_observation"].dtype == np.float32 and i["terminal_observation"].shape == (20,)
               for i in infos)
    assert not np.array_equal(obs, np.array([i["terminal_observation"] for i in infos]))  # auto-reset
    mean, std = evaluate_policy(AnalogBaseline(venv), venv, n_eval_episodes=4)
    assert math.isfinite(mean) and mean < 0
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(160)  # crosses episode ends: bootstraps from the truncated episodes' terminal observations


def test_baselines_work_with_evaluate_policy_on_a_single_env():
    from stable_baselines3.common.evaluation import evaluate_policy

    env = _make("impedance_envs/GripperGrasp-v0", duration=0.03)
    mean, _ = evaluate_policy(AnalogBaseline(env), env, n_eval_episodes=2)
    assert math.isfinite(mean)
    env = _make("impedance_envs/GripperPosition-v0", duration=0.03, action_mode="absolute", control_reference=True)
    mean_n, _ = evaluate_policy(NaiveBaseline(env), env, n_eval_episodes=2)
    mean_a, _ = evaluate_policy(AnalogBaseline(env), env, n_eval_episodes=2)
    assert math.isfinite(mean_n) and math.isfinite(mean_a)
    batched = AnalogBaseline(env).predict(np.zeros((3, 21), np.float32))[0]
    assert batched.shape == (3, 7)


@requires_gl
def test_rgb_array_render():
    env = GripperGraspEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(5, np.float32))
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # a scene, not a blank image
    env.close()


def test_plot_episode_writes_a_figure(tmp_path):
    env = GripperGraspEnv(record=True, duration=0.02)
    env.reset(seed=0)
    for _ in range(20):
        env.step(np.zeros(5, np.float32))
    path = tmp_path / "episode.png"
    env.plot_episode(path)
    assert path.stat().st_size > 10_000
    with pytest.raises(ValueError, match="record=True"):
        GripperGraspEnv().plot_episode()
