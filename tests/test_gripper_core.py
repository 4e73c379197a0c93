"""The gripper core against independent numbers: the issue's LSODA reference figures, scipy's LSODA on the
same equations, closed-form results of Sec. II, and the API's input checking."""

import math

import numpy as np
import pytest

from impedance_envs.gripper import (
    Ball,
    Gains,
    GripperParams,
    SimulationDiverged,
    critical_damping_constants,
    critical_velocity_gain,
    simulate,
)
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.metrics import first_impact
from impedance_envs.gripper.reference import simulate_lsoda

FIG5_BALL = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)
FIG5_PARAMS = GripperParams(differentiator_tau=1e-5, current_loop_tau=1e-5)


def fig5(a, **kw):
    return simulate(0.25, Gains(a=a, b=14.95, c=500.0), FIG5_BALL, (0.0, 0.0), FIG5_PARAMS, **kw)


# Independent figures given with the issue (scipy LSODA, rtol 1e-7, same equations): required agreement
# 1 % on forces, 0.05 mm on positions.
ISSUE_REFERENCE = {
    0.0: dict(peaks=(63.73, 52.45), first=36.8, first_side=1, end=(-7.854e-3, 7.828e-3), end_force=(21.3, 21.9)),
    -0.11: dict(peaks=(37.17, 24.70), first=24.70, first_side=1, end=(-7.857e-3, 7.803e-3)),
}


@pytest.mark.parametrize("a", [0.0, -0.11])
def test_fig5_matches_issue_reference_figures(a):
    ref = ISSUE_REFERENCE[a]
    tr = fig5(a)
    np.testing.assert_allclose(tr.contact_force.max(axis=0), ref["peaks"], rtol=0.01)
    fi = first_impact(tr.time, tr.contact_force)
    assert fi.side == ref["first_side"]  # the ball sits 1 cm toward the right finger
    assert fi.peak == pytest.approx(ref["first"], rel=0.01)
    np.testing.assert_allclose(tr.finger_position[-1], ref["end"], atol=5e-5)
    if "end_force" in ref:
        # "forces ~21.3 and 21.9 N": the ball still rings at 0.25 s, so compare to the quoted 3 digits
        np.testing.assert_allclose(tr.contact_force[-1], ref["end_force"], atol=0.15)


@pytest.mark.parametrize("a", [0.0, -0.11])
def test_default_rk4_agrees_with_lsoda(a):
    """The default step (5 us) against LSODA at rtol 1e-9 on the same derivative (the listing's current
    device, event-located in the reference): measured 0.0002 % / 0.032 % on the peaks and 0.00 / 2.3 um on the
    final positions (a = 0 / -0.11; the a = -0.11 grip still rings at 0.25 s); asserted at 0.1 % and 5 um (a
    tenth of the issue's 0.05 mm)."""
    tr = fig5(a)
    ref = simulate_lsoda(0.25, Gains(a=a, b=14.95, c=500.0), FIG5_BALL, (0.0, 0.0), FIG5_PARAMS, rtol=1e-9)
    np.testing.assert_allclose(tr.contact_force.max(axis=0), ref.contact_force.max(axis=0), rtol=1e-3)
    np.testing.assert_allclose(tr.finger_position[-1], ref.finger_position[-1], atol=5e-6)
    assert first_impact(tr.time, tr.contact_force).peak == pytest.approx(
        first_impact(ref.time, ref.contact_force).peak, rel=1e-3)


def test_interpreted_reference_is_the_compiled_one():
    """``simulate_lsoda(interpreted=True)`` (the plain-scipy side of benchmarks.bench_gripper_core) runs the same
    functions' Python source: the same LSODA steps and, to rounding, the same trajectory (the first 50 ms of the
    Fig. 5b closure: first impact and the driver's slew at the voltage limit both inside)."""
    args = (0.05, Gains(a=-0.11, b=14.95, c=500.0), FIG5_BALL, (0.0, 0.0), FIG5_PARAMS)
    compiled, interpreted = (simulate_lsoda(*args, rtol=1e-6, interpreted=i) for i in (False, True))
    assert interpreted.steps == compiled.steps and len(interpreted.time) == len(compiled.time)
    np.testing.assert_allclose(interpreted.state, compiled.state, rtol=1e-9, atol=1e-12)


def test_adaptive_step_of_appendix_a_agrees_with_fixed_step():
    fixed = fig5(-0.11)
    adaptive = fig5(-0.11, integrator="adaptive")
    # eq. (36) at work: steps both halved (rejected) and doubled, so the accepted steps are not one size
    assert adaptive.rejected_steps > 0
    steps = np.diff(adaptive.time[:-1])
    assert steps.min() < 0.5 * steps.max()
    assert np.all(np.diff(adaptive.time) <= 2e-5 + 1e-12)
    np.testing.assert_allclose(adaptive.contact_force.max(axis=0), fixed.contact_force.max(axis=0), rtol=5e-3)
    np.testing.assert_allclose(adaptive.finger_position[-1], fixed.finger_position[-1], atol=5e-6)


def test_critical_damping_constants_give_paper_velocity_gain():
    # Sec. IV: "critical damping was established by a velocity feedback of 14.95 A-s/m" at c = 500 A/m.
    assert critical_velocity_gain(500.0) == pytest.approx(14.95, abs=0.005)
    k1, k2 = critical_damping_constants()
    p = GripperParams()
    assert k1 == pytest.approx(2 * math.sqrt((0.6 + 1.54e-6 / 0.0081**2) * 0.0081 / 0.0446), rel=1e-12)
    assert k2 == pytest.approx((0.5 + 2.74e-6 / 0.0081**2) * 0.0081 / 0.0446, rel=1e-12)
    assert p.force_per_amp * 500 == pytest.approx(2753, abs=1)  # "a spring rate of about 2750 N/m"


def test_free_finger_oscillates_at_servo_resonance():
    """Position feedback alone (Sec. II (17)): omega = sqrt(c*Km/rg / (M + m/rg^2)) = 66.45 rad/s at c = 500.
    Small step (0.5 mm) so that neither driver limit is reached; backlash and the driver pole shift it by
    well under 1 %."""
    p = GripperParams()
    c = 500.0
    tr = simulate(0.5, Gains(c=c), None, (-0.03125, 0.03125), p)
    x = tr.finger_position[:, 0] + 0.03125
    crossings = tr.time[1:][np.diff(np.sign(x)) > 0]
    period = np.mean(np.diff(crossings))
    omega = math.sqrt(c * p.force_per_amp / p.effective_mass)
    assert 2 * math.pi / period == pytest.approx(omega, rel=0.01)
    assert np.abs(tr.motor_current).max() < p.current_limit


def test_initial_state_is_at_rest():
    p = GripperParams()
    x = dyn.initial_state(p, FIG5_BALL)
    dx = np.empty(dyn.N_STATE)
    dyn.derivative(0.0, x, x[0], x[4], 0.0, 0.0, 0.0, 0.0, 0, Gains(a=-0.11, b=14.95, c=500).to_array(),
                   dyn.pack_params(p, FIG5_BALL), dx)
    np.testing.assert_array_equal(dx, 0.0)


def test_trajectory_fields_shapes_and_signs():
    tr = fig5(0.0)
    n = len(tr.time)
    assert np.all(np.diff(tr.time) <= 2e-5 + 1e-12) and tr.time[-1] == pytest.approx(0.25)
    for name, shape in [("finger_position", (n, 2)), ("contact_force", (n, 2)), ("motor_current", (n, 2)),
                        ("motor_voltage", (n, 2)), ("ball_position", (n,))]:
        assert getattr(tr, name).shape == shape, name
    # the contact force is App. B's law recomputed from the recorded states (one-sided spring-damper)
    b, x, v = FIG5_BALL, tr.finger_position, tr.finger_velocity
    pen = np.stack([x[:, 0] - tr.ball_position + b.radius, tr.ball_position + b.radius - x[:, 1]], axis=1)
    rate = np.stack([v[:, 0] - tr.ball_velocity, tr.ball_velocity - v[:, 1]], axis=1)
    law = np.where(pen > 0, np.maximum(b.stiffness * pen + b.damping * rate, 0.0), 0.0)
    np.testing.assert_allclose(tr.contact_force, law, rtol=1e-12, atol=1e-12)
    assert (law > 0).any(axis=0).all()


def _circuit_residual(tr):
    """Per recorded step: the voltage the armature circuit needs, Ra*Ia + Ka*w + La*dIa/dt, with dIa/dt the
    step's difference quotient and Ia, w the step's trapezoid means, and its difference from the step's mean
    reported voltage (the integral of La dIa/dt = V - Ra*Ia - Ka*w over the step, divided by h). Trapezoid
    error O(h^2) on smooth pieces; a step across a kink of Ia (clip, switch of the current device) is off by
    up to half the jump of La*dIa/dt."""
    p = tr.params
    ia = tr.motor_current
    w = tr.state[:, [3, 7]]
    h = np.diff(tr.time)[:, None]
    mid = lambda a: 0.5 * (a[1:] + a[:-1])  # noqa: E731
    needed = p.armature_resistance * mid(ia) + p.emf_constant * mid(w) + p.armature_inductance * np.diff(ia, axis=0) / h
    return needed, needed - mid(tr.motor_voltage)


@pytest.mark.parametrize("case", ["fig5a", "fig4a_step"])
def test_driver_voltage_is_the_armature_circuit(case):
    """The driver voltage is what the armature circuit needs, V = Ra*Ia + Ka*w + La*dIa/dt (App. B V1, V2),
    recomputed here from the recorded current and motor speed; it never exceeds +-Vmax = 50 V; and while the
    voltage is off its limit the armature current is the driver output clipped to +-Imax (the listing's
    ``Ia1 = y[16]`` with the clip). Fig. 5a (ball) and the Fig. 4a full-travel step, which drives the current
    into its 8 A clip and then, as the back-EMF Ka*w grows, makes Ra*Imax + Ka*w exceed 50 V (at w = 23 rad/s):
    from then on the voltage is held at the limit and the current falls (Sec. IV: "the current goes to nearly
    -8 amps but then decreases ... due to the induced back EMF"). Every 5 us step recorded. Measured with the
    clipped command's rate taken as 0 while the clip holds: residual 99th percentile 4e-5 V (Fig. 5a) and
    3e-4 V (Fig. 4a), above 0.2 V on 0.004 % of the Fig. 5a steps (across kinks of Ia, at most 0.68 V); asserted
    at 0.2 V on 99 % of the steps and |V| <= 50.2 V on 99 %. (The core as merged returns the command's rate
    while the command is beyond the clip and moving back: 2.7 % and 95 % of the steps are off by more than
    0.2 V, and the needed voltage reaches 52.9 V and 60.2 V while the current is held at 8 A.)"""
    if case == "fig5a":
        tr = fig5(0.0, sample_interval=5e-6)
    else:
        tr = simulate(0.03, Gains(c=4000.0), None, (0.0, 0.0), GripperParams(), sample_interval=5e-6)
    p = tr.params
    needed, residual = _circuit_residual(tr)
    needed, residual = needed[:-1], residual[:-1]  # the final record is read out after the run
    assert np.mean(np.abs(residual) < 0.2) > 0.99, np.percentile(np.abs(residual), [50, 99, 100])
    assert np.mean(np.abs(needed) < p.voltage_limit + 0.2) > 0.99, np.abs(needed).max()
    if case == "fig5a":
        # off the voltage limit the current is the clipped driver state (the listing device, the default)
        assert p.current_model == "listing"
        free = np.abs(tr.motor_voltage[:-1]) < p.voltage_limit - 0.5
        ic = np.clip(tr.current_command[:-1], -p.current_limit, p.current_limit)
        assert free.mean() > 0.5
        np.testing.assert_allclose(tr.motor_current[:-1][free], ic[free], rtol=0, atol=1e-6)
    else:
        # held at -50 V while the back-EMF grows, the right current falls from its 8 A clip
        late = (tr.time > 0.01) & (tr.time < 0.02)
        np.testing.assert_allclose(tr.motor_voltage[late, 1], -p.voltage_limit, atol=1e-9)
        assert np.abs(tr.motor_current[late, 1]).max() < 7.8


def test_driver_limits_saturate_on_a_large_step():
    """Fig. 4a set-up: a full-travel step with stiff position feedback saturates the voltage at 50 V while the
    current heads for 8 A, then back-EMF takes over (Sec. IV)."""
    tr = simulate(0.05, Gains(c=4000.0), None, (0.0, 0.0), GripperParams())
    v = tr.motor_voltage[:, 1]
    assert v.min() == pytest.approx(-50.0)
    assert np.abs(tr.motor_current).max() > 6.0
    assert np.abs(tr.motor_current).max() <= 8.0 + 1e-6


def test_batched_kernel_equals_single_kernel_bitwise():
    p = GripperParams()
    pk = dyn.pack_params(p, FIG5_BALL)
    g = Gains(a=-0.11, b=14.95, c=500.0).to_array()
    n = 4000
    u = np.zeros((n, 2))
    x = dyn.initial_state(p, FIG5_BALL)
    aux = dyn.new_aux()
    dyn.advance(x, 5e-6, n, u, np.zeros((0, 2)), g, pk, 0, aux, 0, np.empty((0, 20)), np.empty((0, dyn.N_OUT)))
    N = 3
    X = np.tile(dyn.initial_state(p, FIG5_BALL), (N, 1))
    AUX = np.zeros((N, dyn.N_AUX))
    dyn.advance_batch(X, 5e-6, n, np.zeros((N, n, 2)), np.zeros((N, 0, 2)), np.tile(g, (N, 1)),
                      np.tile(pk, (N, 1)), 0, AUX)
    for i in range(N):
        np.testing.assert_array_equal(X[i], x)
        np.testing.assert_array_equal(AUX[i], aux)


def test_divergence_raises_or_is_flagged_never_nan():
    # An RK4 step of 60 us is beyond the stability limit of the 10 us poles (2.785 * 10 us = 27.9 us): the
    # integration blows up within a few hundred steps.
    with pytest.raises(SimulationDiverged, match="diverged"):
        simulate(0.1, Gains(a=-0.11, b=14.95, c=500.0), FIG5_BALL, (0.0, 0.0), step=6e-5)
    tr = simulate(0.1, Gains(a=-0.11, b=14.95, c=500.0), FIG5_BALL, (0.0, 0.0), step=6e-5, on_divergence="flag")
    assert tr.diverged and tr.time[-1] < 0.1
    assert np.all(np.isfinite(tr.state)) and np.all(np.isfinite(tr.outputs))


@pytest.mark.parametrize("call, field", [
    (lambda: GripperParams(finger_mass=-0.1), "finger_mass"),
    (lambda: GripperParams(backlash=float("nan")), "backlash"),
    (lambda: GripperParams(no_such_field=1.0), "no_such_field"),
    (lambda: Gains(b=float("nan")), "b"),
    (lambda: Gains(q=1.0), "q"),
    (lambda: Ball(mass=-1.0), "mass"),
    (lambda: Ball(radius=0.01, position=0.03), "position"),
    (lambda: simulate(0.0), "duration"),
    (lambda: simulate(-1.0), "duration"),
    (lambda: simulate(0.01, reference=(0.0, float("nan"))), "reference"),
    (lambda: simulate(0.01, step=0.0), "step"),
    (lambda: simulate(0.01, params=GripperParams(control_sample_rate=3000.0)), "control_sample_rate"),
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(ValueError, match=field):
        call()


def test_sensor_noise_is_seeded_and_sized_by_snr():
    p = GripperParams(sensor_snr_db=50.0)
    # s/n 50 dB against a full-travel sinusoid: 0.038/(2*sqrt 2) * 10**-2.5 = 42.5 um RMS
    assert p.sensor_noise_rms == pytest.approx(0.038 / (2 * math.sqrt(2)) * 10**-2.5)
    g = Gains(b=5.0, c=500.0)
    a = simulate(0.02, g, None, (0.0, 0.0), p, seed=3)
    b = simulate(0.02, g, None, (0.0, 0.0), p, seed=3)
    c = simulate(0.02, g, None, (0.0, 0.0), p, seed=4)
    np.testing.assert_array_equal(a.state, b.state)
    assert not np.array_equal(a.state, c.state)


def _measured_noise(tr):
    """x_measured - x from a record: the velocity differentiator sees y = x + n, and its output is
    (y - x10)/RC (App. B dy[10]), so n = x10 + RC*velocity_estimate - x. The final record is read without
    noise and is dropped."""
    rc = tr.params.differentiator_tau
    y = tr.state[:, [10, 12]] + rc * tr.velocity_estimate
    return (y - tr.finger_position)[:-1]


@pytest.mark.parametrize("snr_db", [50.0, 90.0])
def test_sensor_noise_measured_in_a_run_has_the_snr_level(snr_db):
    """Sec. V: s/n 50 dB at first, 90 dB after the sensor fix, the signal being the RMS of a full-travel
    sinusoid, 0.038/(2*sqrt 2) m: 42.5 um and 0.425 um RMS. Measured from a 0.2 s run as x_measured - x: each
    sample held for 100 us (the sensor's rise time), so 2 x 2000 independent samples and a 1.1 % standard error
    of the RMS; asserted at 5 %. The two fingers' noises are independent."""
    p = GripperParams(sensor_snr_db=snr_db)
    expected = 0.038 / (2 * math.sqrt(2)) * 10 ** (-snr_db / 20)
    tr = simulate(0.2, Gains(b=5.0, c=500.0), None, (0.0, 0.0), p, seed=11)
    n = _measured_noise(tr)
    assert np.sqrt(np.mean(n**2)) == pytest.approx(expected, rel=0.05)
    assert abs(np.mean(n)) < 5 * expected / math.sqrt(4000)
    assert abs(np.corrcoef(n[:, 0], n[:, 1])[0, 1]) < 0.1
    # held: records 20 us apart repeat within each 100 us sample (4 of 5 differences are 0)
    same = np.isclose(np.diff(n[:, 0]), 0.0, rtol=0, atol=1e-6 * expected)
    assert same.mean() == pytest.approx(0.8, abs=0.02)


def test_env_sensor_noise_has_the_snr_level():
    """GripperPosition-v0 runs with Sec. V's 90 dB sensor: its observed finger positions minus the true ones
    (``info["privileged"]``) have an RMS of 0.425 um, within 5 % over 2 x 2000 steps (one independent sample per
    1 ms step; standard error 1.1 %)."""
    import gymnasium as gym

    from impedance_envs._registration import NAMESPACE

    env = gym.make(f"{NAMESPACE}/GripperPosition-v0")
    assert env.unwrapped.params.sensor_snr_db == 90.0
    expected = 0.038 / (2 * math.sqrt(2)) * 10 ** (-90.0 / 20)
    noise = []
    obs, info = env.reset(seed=5)
    action = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
    while len(noise) < 2000:
        obs, _, term, trunc, info = env.step(action)
        true = np.asarray(info["privileged"]["finger_position"])
        noise.append(np.asarray(obs[:2], dtype=np.float64) * 0.03175 - true)
        if term or trunc:
            obs, info = env.reset()
    env.close()
    n = np.array(noise)
    assert np.sqrt(np.mean(n**2)) == pytest.approx(expected, rel=0.05)


def test_quantization_grids():
    hw = GripperParams.hardware()
    # Sec. II: 10-bit command DACs, "a positioning resolution of about 40 um"
    lsb = 0.038 / 1023
    assert float(hw.quantize_command(0.001)) == pytest.approx(round(0.001 / lsb) * lsb)
    assert lsb == pytest.approx(37e-6, rel=0.01)
    # "controllable from zero to about 23,000 N/m in increments of about 90 N/m"
    q = Gains(c=500.0).quantized(hw)
    step_n_per_m = hw.max_position_gain / 255 * hw.force_per_amp
    assert step_n_per_m == pytest.approx(90.2, abs=0.5)
    assert abs(q.c - 500.0) <= 0.5 * hw.max_position_gain / 255 + 1e-9


def test_sampled_control_needs_an_integer_step_ratio_and_holds_the_command():
    p = GripperParams(control_sample_rate=5000.0)
    tr = simulate(0.01, Gains(b=14.95, c=500.0), None, (0.0, 0.0), p, step=5e-6, sample_interval=5e-6)
    # zero-order hold: the driver input changes only every 200 us = 40 steps
    cmd = tr.outputs[:, dyn.O_CMD1]
    changes = np.flatnonzero(np.diff(cmd) != 0) + 1
    assert len(changes) > 10 and np.all(changes % 40 == 0)
    with pytest.raises(ValueError, match="control_sample_rate"):
        simulate(0.01, params=GripperParams(control_sample_rate=3000.0), step=1e-5)


def test_kernel_tracks_the_first_impact_like_the_metric():
    """The bookkeeping's first impact (every step) equals metrics.first_impact on a record of every step."""
    tr = fig5(-0.11, sample_interval=5e-6)
    fi = first_impact(tr.time, tr.contact_force)
    assert tr.aux[dyn.A_FI_STATE] == 2.0 and tr.aux[dyn.A_FI_SIDE] == fi.side
    assert tr.aux[dyn.A_FI_PEAK] == pytest.approx(fi.peak, rel=1e-12)
    assert tr.aux[dyn.A_FI_TIME] == pytest.approx(fi.time, abs=1e-12)


def test_arm_acceleration_swings_the_free_fingers_quasi_statically():
    """Sec. IV: arm motion swings the fingers. A body acceleration alpha*sin(wt) is a pseudo-force -M*alpha on
    each finger; at 1 Hz, far below the servo resonance (66 rad/s at c = 500), the finger follows
    x = -M*alpha/k / (1 - (w/wn)^2): 2.20 mm for 10 m/s^2. Both fingers move together (common mode)."""
    p = GripperParams(arm_acceleration=10.0, arm_frequency=1.0)
    u = (-0.02, 0.02)
    tr = simulate(2.5, Gains(b=14.95, c=500.0), None, u, p)
    k = 500.0 * p.force_per_amp
    wn = math.sqrt(k / p.effective_mass)
    expected = p.finger_mass * 10.0 / k / (1 - (2 * math.pi / wn) ** 2)
    late = tr.time > 1.5
    dev = tr.finger_position[late] - np.array(u)
    assert dev[:, 0].max() == pytest.approx(expected, rel=0.02)
    assert dev[:, 0].min() == pytest.approx(-expected, rel=0.02)
    np.testing.assert_allclose(dev[:, 0], dev[:, 1], atol=1e-6)
