"""The gripper core against anchors it does not share code with.

1. An independent implementation of Brown's (1985) App. B state equation (tests/anchors/brown_appendix_b.py:
   scalar Python from the listing and Sec. IV's table, scipy DOP853, the listing's current device as an
   event-driven hybrid) on one short run per regime (tests/anchors/cases.py), compared sample by sample with
   ``simulate`` for both current devices.
2. Numbers frozen from that independent model (tests/anchors/make_reference.py regenerates them).
3. Closed forms that need no solver: the contact resonance of a ball between locked fingers, the static grip
   and gear deflection of the servo spring c*Km/rg, the impulse-momentum balance of the first impact, and the
   energy balance of a free ring-down.

Tolerances are set from measured errors (numbers in each test) so that a 2 % change of any mass, stiffness or
gain inside the core fails at least one test: tests/mutation/run_mutations.py plants such changes and checks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from anchors.cases import CASES, DEVICES, core_params, run_core, run_independent

from impedance_envs.gripper import Ball, Gains, GripperParams, simulate
from impedance_envs.gripper.metrics import first_impact

# --- 1. core against the independent model, sample by sample ---------------------------------------------------
# Measured max |core - independent| over the run (core: RK4 at the default 5 us; independent: DOP853 at rtol 1e-9,
# whose own error, against rtol 1e-11, is below 1e-6 of every number here) for each case and device, per channel:
# F contact force / its peak, x finger positions [m], th rack-side motor positions rg*theta [m] (backlash case),
# I armature currents [A]. Each tolerance is about 3x the larger measured value of the two devices. The listing
# column was measured with the core's clipped-command rate set to 0 while the clip holds (see
# test_gripper_core.py::test_driver_voltage_is_the_armature_circuit): with the rate the merged core returns there,
# the listing device holds 8 A beyond the voltage limit and the listing rows fail (x errors of 46 um to 1.6 mm).
TOL = {
    # case:           F       x       th      I         measured first_order | listing
    "fig5_a0":      (1e-4, 3e-7, 1e-6, 1e-2),    # F 2.4e-5|3.7e-6 x 9.9e-8|1.1e-8 th 2.7e-7|1.9e-7 I 2.2e-3|5.6e-4
    "fig5_a-0.11":  (1.2e-3, 3e-6, 6e-6, 0.8),   # F 2.0e-4|3.9e-4 x 5.8e-7|1.1e-6 th 1.3e-6|1.9e-6 I 0.22|0.28
    "stiff_ball":   (8e-4, 3e-7, 1.5e-6, 1.5e-2),  # F 2.5e-4|1.6e-5 x 9.9e-8|3.6e-8 th 4.3e-7|3.1e-7 I 2.2e-3|4.8e-3
    "damped_ball":  (7e-3, 1e-6, 1.5e-6, 2e-2),  # F 2.2e-3|1.5e-3 x 2.7e-7|1.2e-7 th 4.2e-7|1.9e-7 I 5.8e-3|3.9e-3
    "common_mode":  (1e-4, 3e-7, 1.5e-6, 5e-2),  # F 2.5e-5|4.2e-6 x 9.9e-8|2.2e-8 th 4.1e-7|4.2e-7 I 1.2e-2|1.4e-2
    "backlash":     (1.5e-4, 8e-7, 3e-5, 1e-1),  # F 4.1e-5|3.4e-5 x 2.3e-7|2.7e-7 th 8.5e-6|7.8e-6 I 2.7e-2|2.5e-2
    "slew":         (0.0, 5e-6, 5e-6, 4e-2),     # F 0|0 x 1.4e-6|7.6e-10 th 1.4e-6|1.9e-8 I 1.3e-2|3.4e-5
}


def trace_errors(core, ind) -> dict:
    assert len(core.time) == len(ind.time)
    np.testing.assert_allclose(core.time, ind.time, atol=1e-12)
    peak = ind.contact_force.max()
    rg = core.params.pinion_radius
    return dict(
        F=np.abs(core.contact_force - ind.contact_force).max() / peak if peak > 0 else 0.0,
        x=np.abs(core.finger_position - ind.finger_position).max(),
        th=rg * np.abs(core.motor_angle - ind.motor_angle).max(),
        I=np.abs(core.motor_current - ind.current).max(),
    )


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("name", list(CASES))
def test_core_matches_independent_model(name, device):
    ind = run_independent(name, device)
    core = run_core(CASES[name], device)
    err = trace_errors(core, ind)
    tol = dict(zip(["F", "x", "th", "I"], TOL[name], strict=False))
    bad = {k: (err[k], tol[k]) for k in err if err[k] > tol[k]}
    assert not bad, f"{name}/{device}: (error, tolerance) {bad}"
    if CASES[name].ball is not None:
        assert ind.contact_force.max() > 10.0  # the case does reach the contact regime it is meant to test


def test_listing_hybrid_is_the_limit_of_the_literal_listing():
    """The independent model's event-driven listing device is the dt -> 0 limit of the listing as printed
    (``Ia_sv`` from the previous step, implicit Euler beyond +-Vmax, fixed-step RK4): on the Fig. 4a step (the
    current slews to its 8 A clip, tracks it, then the back-EMF forces the voltage limit again), the literal
    listing converges to it at first order in dt. Measured over 5 ms: 3.5e-8 m / 0.026 A at dt = 2 us,
    1.8e-8 m / 0.013 A at 1 us."""
    from anchors.brown_appendix_b import Model

    c = CASES["slew"]
    hybrid = Model(c.params, c.gains, c.ball, c.reference, "listing").run(5e-3, np.arange(51) * 1e-4)
    errs = []
    for dt in (2e-6, 1e-6):
        _, x, i = Model(c.params, c.gains, c.ball, c.reference, "listing").run_literal(5e-3, dt, round(1e-4 / dt))
        errs.append((np.abs(x - hybrid.finger_position).max(), np.abs(i - hybrid.current).max()))
    (x2, i2), (x1, i1) = errs
    assert x1 < 3e-8 and i1 < 0.02
    assert x2 / x1 == pytest.approx(2.05, abs=0.45) and i2 / i1 == pytest.approx(2.05, abs=0.45)  # first order


def test_backlash_case_rattles_in_the_band():
    """The backlash anchor is meant to exercise the band: during the approach the finger leaves the driving
    face (|rg*theta - x| < H) and comes back, on both models, at the same times to a sample."""
    ind = run_independent("backlash", "listing")
    core = run_core(CASES["backlash"], "listing")
    H = CASES["backlash"].params.backlash
    rg = CASES["backlash"].params.pinion_radius

    def in_band(tr_theta, tr_x):
        return np.abs(rg * tr_theta - tr_x) < H

    a = in_band(ind.motor_angle, ind.finger_position)
    b = in_band(core.motor_angle, core.finger_position)
    entries = np.flatnonzero(np.diff(a[:, 1].astype(int)) == 1)
    assert len(entries) >= 2  # left the driving face more than once after the start
    assert (a != b).sum() <= 4 * len(entries) + 4  # switching instants agree within a sample or two


def test_slew_case_is_voltage_limited():
    """The slew anchor: the voltage sits at -50 V while the current slews (Fig. 4a: "initially the voltage is
    saturated at -50 volts", the right finger closing toward -x), on both models."""
    ind = run_independent("slew", "listing")
    core = run_core(CASES["slew"], "listing")
    early = ind.time < 1e-3
    np.testing.assert_allclose(ind.voltage[early, 1], -50.0, atol=1e-9)
    np.testing.assert_allclose(core.motor_voltage[early, 1], -50.0, atol=1e-6)
    # the current slews by the armature circuit: La dI/dt = V - Ra I - Ka w (about 18,000 A/s at start)
    p = CASES["slew"].params
    i = np.searchsorted(ind.time, 2e-4)
    di = np.gradient(core.motor_current[:, 1], core.time)[i]
    expect = (-50.0 - p.armature_resistance * core.motor_current[i, 1]
              - p.emf_constant * core.state[i, 7]) / p.armature_inductance
    assert di == pytest.approx(expect, rel=2e-3)


# --- 2. numbers frozen from the independent model ---------------------------------------------------------------
# Produced by ``python tests/anchors/make_reference.py`` (independent model, DOP853 at rtol 1e-11; do not edit
# by hand): peak contact forces (left, right) [N] and finger positions at the end of the run (left, right) [m].
FROZEN = {
    "fig5_a0/listing": dict(peaks=(63.7439943, 43.042206), end=(-9.223003295e-03, 6.328357354e-03)),
    "fig5_a0/first_order": dict(peaks=(63.7273251, 43.0590786), end=(-9.225403301e-03, 6.327293051e-03)),
    "fig5_a-0.11/listing": dict(peaks=(37.4703047, 24.8006697), end=(-1.074924115e-02, 6.773260133e-03)),
    "fig5_a-0.11/first_order": dict(peaks=(37.1664507, 24.7003646), end=(-1.074832197e-02, 6.769191445e-03)),
    "stiff_ball/listing": dict(peaks=(694.24947, 388.214604), end=(-1.256683286e-02, 1.268367770e-02)),
    "stiff_ball/first_order": dict(peaks=(694.043111, 388.298614), end=(-1.256848034e-02, 1.268073058e-02)),
    "damped_ball/listing": dict(peaks=(0, 733.767813), end=(-9.032391769e-03, 1.120588679e-02)),
    "damped_ball/first_order": dict(peaks=(0, 723.329306), end=(-9.028889267e-03, 1.120329395e-02)),
    "common_mode/listing": dict(peaks=(61.3985188, 36.874804), end=(-8.653453598e-03, 6.558742928e-03)),
    "common_mode/first_order": dict(peaks=(61.3808834, 36.8925966), end=(-8.655898494e-03, 6.558340628e-03)),
    "backlash/listing": dict(peaks=(62.9355998, 36.3936911), end=(-7.243719394e-03, 8.979853322e-03)),
    "backlash/first_order": dict(peaks=(62.9181913, 36.3871257), end=(-7.245185288e-03, 8.977719647e-03)),
    "slew/listing": dict(peaks=(0, 0), end=(-2.736914608e-03, 2.736914608e-03)),
    "slew/first_order": dict(peaks=(0, 0), end=(-2.737075395e-03, 2.737075395e-03)),
}


@pytest.mark.parametrize("key", sorted(FROZEN))
def test_frozen_numbers(key):
    """The independent model still gives its frozen numbers (a changed default in GripperParams or Ball moves
    them), and so does the core, within the trace tolerances above."""
    name, device = key.split("/")
    ref = FROZEN[key]
    ind = run_independent(name, device)
    np.testing.assert_allclose(ind.contact_force.max(axis=0), ref["peaks"], rtol=5e-6, atol=1e-9)
    np.testing.assert_allclose(ind.finger_position[-1], ref["end"], rtol=0, atol=5e-9)
    core = run_core(CASES[name], device)
    tf, tx = TOL[name][0], TOL[name][1]
    peak = max(ref["peaks"])
    np.testing.assert_allclose(core.contact_force.max(axis=0), ref["peaks"], rtol=0, atol=tf * peak + 1e-12)
    np.testing.assert_allclose(core.finger_position[-1], ref["end"], rtol=0, atol=tx)


def test_defaults_are_the_papers_table():
    """Sec. IV's motor and rack-and-pinion table and App. B's kg, pg and driver pole, as the defaults."""
    p = GripperParams()
    table = dict(armature_resistance=6.12, armature_inductance=0.00275, emf_constant=0.0446,
                 torque_constant=0.0446, armature_inertia=1.54e-6, armature_damping=2.74e-6, pinion_radius=0.0081,
                 backlash=5.08e-5, finger_mass=0.6, finger_damping=0.5, gear_stiffness=4.16e6,
                 gear_damping=322.32, driver_tau=1.2e-4, voltage_limit=50.0, current_limit=8.0)
    assert {k: getattr(p, k) for k in table} == table


# --- 3. closed forms ------------------------------------------------------------------------------------------
def test_contact_resonance_of_a_ball_between_locked_fingers():
    """A ball pressed between two fingers that cannot move is a mass m3 on two springs k3 with two dampers p3:
    omega_d = sqrt(2 k3/m3 - (p3/m3)^2) = 199.98999975 rad/s for the Fig. 5 ball.

    The fingers are locked by a finger mass of 1e6 kg with the amplifier off (all gains 0, so the current is 0
    and the motors exert nothing): the ~10 N contact forces move them by < 0.1 um in 0.1 s (checked), which
    changes omega by m3/M ~ 5e-7. Both contacts stay compressed (0.5 mm preload against a 0.5 mm swing), so the
    oscillator is linear. Measured: 1.3e-7 relative (zero crossings interpolated on the 5 us grid); asserted at
    2e-5 -- a 2 % change of m3 or k3 moves omega by 1 %."""
    ball = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=5e-4)
    locked = GripperParams(finger_mass=1e6)
    tr = simulate(0.1, Gains(), ball, (0.0, 0.0), locked, initial=(-0.009, 0.009), sample_interval=5e-6)
    assert np.abs(tr.finger_position - [-0.009, 0.009]).max() < 1e-7
    x, t = tr.ball_position, tr.time
    i = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    crossings = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    assert len(crossings) >= 3
    omega = 2 * math.pi / np.mean(np.diff(crossings))
    expected = math.sqrt(2 * ball.stiffness / ball.mass - (ball.damping / ball.mass) ** 2)
    assert omega == pytest.approx(expected, rel=2e-5)


def test_static_grip_is_the_servo_spring_against_the_ball():
    """At rest the servo of each finger is a spring kc = c*Km/rg toward its command (Sec. II (17)); against a
    centred ball of stiffness k3 and radius R: |x| = k3*R/(kc + k3), grip F = kc*|x|. Fig. 5 (c = 500 A/m,
    1e4 N/m, R = 1 cm): x = -+7.8412 mm, F = 21.588 N (the paper-facts' "near +-7.85 mm, near 21.5 N").
    The armature current is c*|x| = 3.9206 A and the voltage Ra*I = 23.994 V (w = 0), and the gear sits on its
    face deflected by F/kg beyond the backlash: |rg*theta - x| = H + F/kg = 55.989 um.

    Started near the grip, the run has settled to 1e-10 m by 0.2 s (measured); asserted at 1e-8 m (a 2 %
    change of c or k3 moves x by 34 um, of kg the gear deflection by 0.1 um, of H by 1 um)."""
    p = GripperParams()
    c = 500.0
    ball = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.0)
    tr = simulate(0.25, Gains(b=14.95, c=c), ball, (0.0, 0.0), p, initial=(-0.0079, 0.0079))
    kc = c * p.torque_constant / p.pinion_radius
    x = ball.stiffness * ball.radius / (kc + ball.stiffness)
    F = kc * x
    assert x == pytest.approx(7.8412e-3, abs=1e-7) and F == pytest.approx(21.588, abs=1e-3)
    np.testing.assert_allclose(tr.finger_position[-1], [-x, x], atol=1e-8)
    np.testing.assert_allclose(tr.contact_force[-1], [F, F], rtol=1e-6)
    np.testing.assert_allclose(tr.motor_current[-1], [c * x, -c * x], rtol=1e-6)
    np.testing.assert_allclose(tr.motor_voltage[-1], [p.armature_resistance * c * x, -p.armature_resistance * c * x],
                               rtol=1e-6)
    slip = p.pinion_radius * tr.motor_angle[-1] - tr.finger_position[-1]
    d = p.backlash + F / p.gear_stiffness
    np.testing.assert_allclose(slip, [d, -d], rtol=0, atol=1e-9)


def test_first_impact_impulse_equals_the_ball_momentum_change():
    """Newton for the ball through the first impact of Fig. 5a: the integral of the net contact force
    (f2 - f3) from just before touch-down to the sample where the finger lets go equals m3 times the change of
    the ball's velocity. Trapezoid rule on every 5 us step; measured 3.0e-6 relative (the force jumps by
    p3*v at touch-down); asserted at 3e-5 (a 2 % error of the ball mass in the core gives 2 %)."""
    ball = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)
    tr = simulate(0.04, Gains(b=14.95, c=500.0), ball, (0.0, 0.0), GripperParams(), sample_interval=5e-6)
    fi = first_impact(tr.time, tr.contact_force)
    assert fi.side == 1
    f = tr.contact_force[:, 1]
    i0 = int(np.argmax(f > 0)) - 1
    i1 = i0 + 1 + int(np.argmax(f[i0 + 1:] == 0))
    assert f[i0] == 0 and f[i1] == 0 and i1 - i0 > 100
    w = slice(i0, i1 + 1)
    impulse = np.trapezoid(tr.contact_force[w, 0] - tr.contact_force[w, 1], tr.time[w])
    dp = ball.mass * (tr.ball_velocity[i1] - tr.ball_velocity[i0])
    assert abs(dp) > 0.3  # a real impact: ~0.41 N s
    assert impulse == pytest.approx(dp, rel=3e-5)


def _characteristic_roots(p: GripperParams, a: float, b: float, c: float) -> np.ndarray:
    """Roots of one finger mode's loop (Sec. II (17) with App. B's electronics, a rigid gear):
    (m s^2 + Pm s)(1 + tau_d s)(1 + RC s)^2 + Kf*(c (1 + RC s)^2 + b s (1 + RC s) + a s^2) = 0, with
    m = M + m_arm/rg^2, Pm = P + p/rg^2, Kf = Km/rg, the driver pole tau_d and the two RC poles of the
    differentiators (velocity s/(1 + RC s), acceleration s^2/(1 + RC s)^2)."""
    P = np.polynomial.polynomial
    kf = p.torque_constant / p.pinion_radius
    m = p.finger_mass + p.armature_inertia / p.pinion_radius**2
    pm = p.finger_damping + p.armature_damping / p.pinion_radius**2
    rc2 = P.polymul([1, p.differentiator_tau], [1, p.differentiator_tau])
    mech = P.polymul(P.polymul([0, pm, m], [1, p.driver_tau]), rc2)
    ctrl = kf * P.polyadd(P.polyadd(c * rc2, b * P.polymul([0, 1], [1, p.differentiator_tau])), [0, 0, a])
    return P.polyroots(P.polyadd(mech, ctrl))


def _dominant_mode(z: np.ndarray, t: np.ndarray, t0: float = 0.004, every: int = 10) -> complex:
    """sigma + j*omega of a free damped oscillation from its samples: least squares on the two-term recurrence
    z[k+2] = a1 z[k+1] + a2 z[k] (exact for one complex pole pair) on every ``every``-th sample after ``t0``."""
    sel = np.flatnonzero(t >= t0)[::every]
    zz = z[sel]
    a1, a2 = np.linalg.lstsq(np.stack([zz[1:-1], zz[:-2]], axis=1), zz[2:], rcond=None)[0]
    lam = np.roots([1.0, -a1, -a2]).astype(complex)
    s = np.log(lam) / (t[sel[1]] - t[sel[0]])
    return complex(s[np.argmax(s.imag)])


def test_free_finger_modes_are_the_roots_of_the_linear_loop():
    """All six gains at once, no ball, small steps (0.5 mm, 0.3 mm: currents below 0.6 A, voltages below 7 V, so
    the device never limits). In the listing's global x the loop splits into a differential mode x1 - x2 with
    gains (a, b, c) and a common mode x1 + x2 with (a + 2d, b + 2e, c + 2f) (App. B dy[16], dy[17]). Each decays
    at the dominant root of its characteristic polynomial (:func:`_characteristic_roots`; backlash 0 so that
    the gear is a stiff spring, whose 13,000 rad/s resonance the rigid-gear polynomial leaves out).
    Measured after the fast poles have died out (t > 4 ms): 4.0e-5 (differential) and 1.3e-4 (common) of
    |root|; asserted at 5e-4. With a 2 % change in the core (tests/mutation): a 8e-3, b 4e-3, c 1e-2, d 5e-3,
    e 2e-3, f 3e-3, finger mass 2.6e-2, armature inertia 9e-4 of |root|."""
    p = GripperParams(backlash=0.0)
    g = Gains(a=-0.05, b=2.0, c=500.0, d=-0.01, e=0.5, f=100.0)
    tr = simulate(0.12, g, None, (0.0, 0.0), p, initial=(-0.0005, 0.0003))
    assert np.abs(tr.motor_current).max() < 1.0 and np.abs(tr.motor_voltage).max() < 10.0
    x1, x2 = tr.finger_position.T
    for z, (a, b, c) in ((x1 - x2, (g.a, g.b, g.c)), (x1 + x2, (g.a + 2 * g.d, g.b + 2 * g.e, g.c + 2 * g.f))):
        roots = _characteristic_roots(p, a, b, c)
        expected = roots[np.argmin(np.abs(roots.real))]
        expected = complex(expected.real, abs(expected.imag))
        assert expected.imag > 3 * -expected.real > 0  # an underdamped mode, several cycles in the record
        measured = _dominant_mode(z, tr.time)
        assert abs(measured - expected) < 5e-4 * abs(expected), (measured, expected)


def _ring_down_energy(tr, p: GripperParams, ball: Ball):
    """Mechanical energy and the power of each damper along a record, from the states and the true constants."""
    S = tr.state
    x1, v1, th1, w1, x2, v2, th2, w2, xb, vb = (S[:, i] for i in range(10))
    rg, H, kg, pg = p.pinion_radius, p.backlash, p.gear_stiffness, p.gear_damping
    R, k3, p3 = ball.radius, ball.stiffness, ball.damping

    def one_sided(pen, rate, k, c):  # force, spring part: App. B's contact law (pushes only)
        f = np.where(pen > 0, np.maximum(pen * k + rate * c, 0.0), 0.0)
        return f, k * np.maximum(pen, 0.0)

    def gear(s, sd):  # the gear: a one-sided contact on either face beyond the backlash
        pen = np.abs(s) - H
        f, spring = one_sided(pen, np.sign(s) * sd, kg, pg)
        return f, spring, pen

    E = 0.5 * p.finger_mass * (v1**2 + v2**2) + 0.5 * p.armature_inertia * (w1**2 + w2**2) + 0.5 * ball.mass * vb**2
    D = {}
    ball_power = 0.0
    for pen, rate in ((x1 - xb + R, v1 - vb), (xb + R - x2, vb - v2)):
        f, spring = one_sided(pen, rate, k3, p3)
        E = E + 0.5 * k3 * np.maximum(pen, 0.0) ** 2
        ball_power = ball_power + (f - spring) * rate
    gear_power = 0.0
    for s, sd in ((rg * th1 - x1, rg * w1 - v1), (rg * th2 - x2, rg * w2 - v2)):
        f, spring, pen = gear(s, sd)
        E = E + 0.5 * kg * np.maximum(pen, 0.0) ** 2
        gear_power = gear_power + (f - spring) * np.sign(s) * sd
    D["ball p3"] = ball_power
    D["finger P"] = p.finger_damping * (v1**2 + v2**2)
    D["armature p"] = p.armature_damping * (w1**2 + w2**2)
    D["gear pg"] = gear_power
    return E, D


def test_free_ring_down_energy_balance():
    """Amplifier off (all gains 0: the current device holds Ia = 0 and the motors do no work), the Fig. 5
    ball released from 1.5 mm/0.5 mm compression between free fingers. The mechanical energy (finger, armature
    and ball kinetic energy, ball and gear contact springs) lost over 30 ms equals the energy dissipated by the
    ball damper p3, the finger damping P, the armature damping p and the gear damper pg (each integrated by
    the trapezoid rule from the states, with the contact laws' clipping, on every 5 us step).

    Measured: E0 = 12.500 mJ, loss 0.852 mJ = 0.342 (p3) + 0.436 (P) + 0.036 (p) + 0.039 (pg) mJ, residual
    -0.87 uJ at 5 us (-0.89 at 2.5 us, +0.43 at 1.25 us: quadrature through the gear and contact kinks);
    asserted at 2.5 uJ, 0.3 % of the loss."""
    p = GripperParams()
    ball = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=5e-4)
    tr = simulate(0.03, Gains(), ball, (0.0, 0.0), p, initial=(-0.009, 0.009), sample_interval=5e-6)
    assert np.abs(tr.motor_current).max() < 1e-9
    E, D = _ring_down_energy(tr, p, ball)
    dissipated = {k: np.trapezoid(v, tr.time) for k, v in D.items()}
    assert E[0] == pytest.approx(0.5 * ball.stiffness * (0.0015**2 + 0.0005**2), rel=1e-12)
    for k, v in dissipated.items():
        assert v > 2e-5, k  # every damper takes part
    residual = (E[0] - E[-1]) - sum(dissipated.values())
    assert abs(residual) < 2.5e-6, (E[0] - E[-1], dissipated)


def test_ball_damper_alone_dissipates_the_locked_ring_down():
    """Between locked fingers (as in the resonance test) only the ball damper works: the energy of the ball
    oscillator decays as exp(-2 p3 t/m3) up to the (1e-4) ripple of a damped cycle, and the energy lost
    equals the ball damper's dissipation. Measured over 0.1 s; asserted at 1e-3 of the loss."""
    ball = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=5e-4)
    p = GripperParams(finger_mass=1e6)
    tr = simulate(0.1, Gains(), ball, (0.0, 0.0), p, initial=(-0.009, 0.009), sample_interval=5e-6)
    E, D = _ring_down_energy(tr, p, ball)
    loss = E[0] - E[-1]
    assert loss > 0.25 * ball.stiffness * 5e-4**2  # a third of the oscillation's 2.5 mJ: exp(-2 p3 t/m3)
    assert np.trapezoid(D["ball p3"], tr.time) == pytest.approx(loss, rel=1e-3)


# --- 4. the mutation run ---------------------------------------------------------------------------------------
@pytest.mark.slow
def test_every_two_percent_mutant_of_a_mass_stiffness_or_gain_is_killed(tmp_path):
    """tests/mutation/run_mutations.py: plant each 2 % change in the core, run the anchors, expect failures
    (its own process: it runs pytest once per mutant)."""
    import json
    import os
    import subprocess
    import sys

    script = os.path.join(os.path.dirname(__file__), "mutation", "run_mutations.py")
    out = tmp_path / "mutants.json"
    res = subprocess.run([sys.executable, script, "--json", str(out)], capture_output=True, text=True,
                         timeout=3600)
    table = json.loads(out.read_text())
    from mutation.run_mutations import REQUIRED

    survivors = [m for m in REQUIRED if not table[m]]
    assert not survivors, res.stdout[-3000:]
    assert res.returncode == 0, res.stdout[-3000:]


def test_case_table_is_consistent():
    """Every anchor case has tolerances and a ball where its regime needs one."""
    assert set(TOL) == set(CASES)
    assert all(c.duration <= 0.06 for c in CASES.values())
    assert core_params(GripperParams(), "first_order").current_model == "first_order"
