"""The armature-current device of Brown (1985) App. B (``current_model="listing"``, the default): what the
listing does, that the result does not depend on the integration step, and agreement with the event-located
LSODA reference; the first-order current loop kept as a study option."""

import numpy as np
import pytest

from impedance_envs.gripper import Ball, Gains, GripperParams, simulate
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.layout import S
from impedance_envs.gripper.metrics import first_impact
from impedance_envs.gripper.reference import simulate_lsoda

FIG5_BALL = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)


def fig5(a, duration=0.1, params=GripperParams(), **kw):
    return simulate(duration, Gains(a=a, b=14.95, c=500.0), FIG5_BALL, (0.0, 0.0), params, **kw)


def test_current_model_is_validated_and_defaults_to_the_listing():
    assert GripperParams().current_model == "listing"
    assert GripperParams(current_model="first_order").current_model == "first_order"
    with pytest.raises(ValueError, match="current_model"):
        GripperParams(current_model="ideal")
    with pytest.raises(ValueError, match="current_model"):
        GripperParams(current_model=1.0)


def test_listing_device_tracks_the_clipped_command_or_slews_at_the_voltage_limit():
    """App. B: Ia = clip(y[16], +-Imax) while the needed voltage is within +-Vmax; otherwise V = +-Vmax."""
    tr = fig5(-0.11, sample_interval=5e-6)
    p = GripperParams()
    ic = np.clip(tr.current_command, -p.current_limit, p.current_limit)
    slewing = tr.state[:, [S.SLEW1, S.SLEW2]] != 0.0
    # the closing's 10 cm/s step saturates the drivers (measured: slewing 89 % of the first 10 ms, 26 % of the
    # ringing grip after 30 ms at this marginal a), and the device also tracks (the checks below need both)
    first = tr.time < 0.01
    assert slewing[first].any(axis=1).mean() > 0.5
    assert 0.05 < (~slewing).mean() < 0.95
    np.testing.assert_array_equal(tr.motor_current[~slewing], ic[~slewing])  # tracking: exactly the command
    np.testing.assert_allclose(np.abs(tr.motor_voltage[slewing]), p.voltage_limit, rtol=1e-12)
    assert np.abs(tr.motor_voltage).max() <= p.voltage_limit
    # while tracking the voltage is the listing's Ra*Ia + La*dIa/dt + Ka*w, which the readout also reports
    # (a sample may fall on the instant a slew begins: e still 0, the needed voltage just beyond the limit)
    v_req = tr.outputs[:, [dyn.O_VREQ1, dyn.O_VREQ2]]
    within = ~slewing & (np.abs(v_req) <= p.voltage_limit)
    assert within.sum() > 0.95 * (~slewing).sum()
    np.testing.assert_allclose(tr.motor_voltage[within], v_req[within], atol=1e-9)
    # the slew deficit never points away from the command: V has the sign of Ic - Ia
    e = tr.state[:, [S.SLEW1, S.SLEW2]]
    assert np.all(np.sign(tr.motor_voltage[slewing]) == -np.sign(e[slewing]))


# Measured on this closing (0.1 s): LSODA (rtol 1e-8) vs RK4 at 2.5-20 us. a = 0: first impact and peak within
# 0.0015 %, final positions within 0.01 um at every step. a = -0.11 (a marginally damped grip: slewing drivers
# during the ring): first impact within 0.03 % at 2.5-10 us and 0.2 % at 20 us, peak within 0.04 % / 1 %.
STEP_TOLERANCE = {0.0: {2.5e-6: 2e-5, 5e-6: 2e-5, 1e-5: 3e-5, 2e-5: 5e-5},
                  -0.11: {2.5e-6: 3e-4, 5e-6: 1e-3, 1e-5: 1e-3, 2e-5: 2e-2}}


@pytest.fixture(scope="module")
def lsoda_fig5():
    return {a: simulate_lsoda(0.1, Gains(a=a, b=14.95, c=500.0), FIG5_BALL, (0.0, 0.0), GripperParams(),
                              rtol=1e-8) for a in (0.0, -0.11)}


@pytest.mark.parametrize("a", [0.0, -0.11])
@pytest.mark.parametrize("step", [2.5e-6, 5e-6, 1e-5, 2e-5])
def test_result_does_not_depend_on_the_step(lsoda_fig5, a, step):
    ref = lsoda_fig5[a]
    tr = fig5(a, step=step, sample_interval=1e-5 if step <= 1e-5 else 2e-5)
    tol = STEP_TOLERANCE[a][step]
    assert first_impact(tr.time, tr.contact_force).peak == pytest.approx(
        first_impact(ref.time, ref.contact_force).peak, rel=tol)
    np.testing.assert_allclose(tr.contact_force.max(axis=0), ref.contact_force.max(axis=0), rtol=tol)
    if a == 0.0:
        np.testing.assert_allclose(tr.finger_position[-1], ref.finger_position[-1], atol=5e-8)


def test_lsoda_reference_switches_modes_like_the_listing(lsoda_fig5):
    ref = lsoda_fig5[-0.11]
    p = GripperParams()
    slewing = ref.state[:, [S.SLEW1, S.SLEW2]] != 0.0
    assert slewing.any()
    np.testing.assert_allclose(np.abs(ref.motor_voltage[slewing]), p.voltage_limit, rtol=1e-9)
    ic = np.clip(ref.current_command, -p.current_limit, p.current_limit)
    np.testing.assert_array_equal(ref.motor_current[~slewing], ic[~slewing])


def test_first_order_option_keeps_the_10_us_loop_limit_cycle():
    """The first-order loop (tau_i = 10 us) sustains the ~8 A peak-to-peak current cycle of the Fig. 5b grip
    (measured 8.09 A at 0.4-0.5 s); the listing's device lets it ring down (5.3 A at 0.2-0.3 s, 2.5 A at
    0.4-0.5 s: time constant ~0.27 s, tests/test_gripper_linearize.py)."""
    def ptp(tr, t0):
        m = (tr.time >= t0) & (tr.time < t0 + 0.1)
        return np.ptp(tr.motor_current[m, 0])
    fo = fig5(-0.11, 0.5, GripperParams(current_model="first_order"))
    li = fig5(-0.11, 0.5)
    assert ptp(fo, 0.4) == pytest.approx(8.09, abs=0.05)
    assert ptp(li, 0.2) == pytest.approx(5.27, rel=0.05)
    assert ptp(li, 0.4) == pytest.approx(2.48, rel=0.08)
    # the first-order loop's current is a lag behind the command: Ia != clip(command) even at rest
    assert np.abs(fo.motor_current[-1] - fo.current_command[-1]).max() > 0.0
