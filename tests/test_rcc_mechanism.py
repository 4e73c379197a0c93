"""Validation of the 5-bar linkage in MuJoCo against Kazerooni (1988) Section IV and the Appendix."""

import math

import mujoco
import numpy as np
import pytest

from impedance_envs.rcc import model as M
from impedance_envs.rcc.sim import RccSim
from impedance_envs.rcc.figures import _endpoint, _posed  # the claim rows' posed linkage
from impedance_envs.rcc.params import DEFAULT_PARAMS, INCH, RccParams

P = DEFAULT_PARAMS


def test_l5_from_watt_condition_eq4():
    # (4): l5 = l2 l3 / (l3 - l1) = 1.917^2 / 1.011 = 3.635 in
    assert P.l5 / INCH == pytest.approx(3.6349, abs=1e-3)


def test_nominal_pose_closes_at_fig8_geometry():
    m, d = _posed(P, 0.0, 0.0)
    assert M.closure_violation(m, d) < 1e-12
    np.testing.assert_allclose(_endpoint(m, d) / INCH, [3.635, 0.906], atol=1e-3)
    # motor axes 2.998 in apart, the paper's l0 = 3 in (Section IV)
    assert np.hypot(*M.motor2_position(P)) / INCH == pytest.approx(3.0, abs=0.005)


def test_j0_m0_nominal_match_a1_a2_and_are_diagonal():
    m, d = _posed(P, 0.0, 0.0)
    J0, M0 = M.mujoco_j0_m0(m, d)
    J_a1 = M.jacobian_a1(M.NOMINAL_THETA, P)
    M_a2 = M.mass_matrix_a2(M.NOMINAL_THETA, P)
    np.testing.assert_allclose(J0, J_a1, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(M0, M_a2, rtol=1e-9, atol=1e-14)
    # diagonal: J0 = diag(-l1, -(l4/l2) l5) = diag(-0.906, -1.718) in/rad
    np.testing.assert_allclose(np.diag(J0) / INCH, [-0.906, -1.7179], atol=1e-4)
    assert abs(J0[0, 1]) < 1e-12 * abs(J0[0, 0]) + 1e-15 and abs(J0[1, 0]) < 1e-12
    assert abs(M0[0, 1]) < 1e-12 * M0[0, 0]
    # printed (A2) and the sign-corrected one agree at the nominal pose
    np.testing.assert_allclose(M.mass_matrix_a2(M.NOMINAL_THETA, P, sign_corrected=False), M_a2, rtol=1e-12, atol=1e-18)


def test_j0_m0_off_nominal_match_sign_corrected_a2():
    m, d = _posed(P, math.radians(4.0), math.radians(-3.0))
    J0, M0 = M.mujoco_j0_m0(m, d)
    th = M.thetas_from_qpos(d.qpos)
    np.testing.assert_allclose(J0, M.jacobian_a1(th, P), rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(M0, M.mass_matrix_a2(th, P), rtol=1e-8, atol=1e-12)
    # (A2) as printed gets the off-diagonal term wrong away from the nominal pose (sign of a, c)
    printed = M.mass_matrix_a2(th, P, sign_corrected=False)
    assert abs(printed[0, 1] - M0[0, 1]) > 1.0 * abs(M0[0, 1])


@pytest.mark.parametrize("scale,bound_in", [(1.0, 1e-5), (1.1, None)])
def test_straight_line_along_xt_measured_on_the_linkage(scale, bound_in):
    # Section IV, (3)-(4): the MuJoCo endpoint trajectory over +-5 deg of theta1 (21 poses, the loop
    # closed by the solver). With l5 from (4) it stays on Xt to 1e-5 in, a tenth of the 3.4e-4 in that
    # (3) predicts at 5 deg for an l5 10 % longer; with that longer l5 the linkage does deviate
    # by (3)'s amount.
    p = P.replace(endpoint_length=scale * P.l5)
    m, d0 = _posed(p, 0.0, 0.0)
    e0 = _endpoint(m, d0)
    dev = []
    for a in np.radians(np.linspace(-5, 5, 21)):
        m, d = _posed(p, a, 0.0)
        assert M.closure_violation(m, d) < 1e-12
        dev.append(_endpoint(m, d)[1] - e0[1])
    worst = np.max(np.abs(dev)) / INCH
    if bound_in is not None:
        assert worst < bound_in
    else:
        assert worst == pytest.approx(abs(M.straight_line_deviation_eq3(math.radians(5.0), p)) / INCH, rel=0.02)
        assert worst > 30 * 1e-5


@pytest.mark.parametrize("alpha_deg", [2.0, 5.0])
def test_normal_deviation_eq3_when_eq4_violated(alpha_deg):
    p = P.replace(endpoint_length=1.2 * P.l5)
    m, d0 = _posed(p, 0.0, 0.0)
    m, d = _posed(p, math.radians(alpha_deg), 0.0)
    dy = _endpoint(m, d)[1] - _endpoint(m, d0)[1]
    de = M.straight_line_deviation_eq3(math.radians(alpha_deg), p)
    assert abs(de) / INCH > 1e-4  # clearly non-zero
    # (3) is second order in alpha: relative error O(alpha^2) -> 1 % at 5 deg
    assert dy == pytest.approx(de, rel=0.01)


def test_five_degrees_of_theta4_moves_endpoint_015_in_along_xn():
    m, d0 = _posed(P, 0.0, 0.0)
    e0 = _endpoint(m, d0)
    for sign in (+1, -1):
        m, d = _posed(P, 0.0, sign * math.radians(5.0))
        de = _endpoint(m, d) - e0
        assert abs(de[1]) / INCH == pytest.approx(0.150, abs=0.002)  # Section IV: 0.15 in
        assert abs(de[0]) < 0.05 * abs(de[1])  # nearly pure Xn


def test_endpoint_resolution_from_12_bit_resolvers():
    J = M.jacobian_a1(M.NOMINAL_THETA, P)
    worst = max(abs(J[0, 0]), abs(J[1, 1])) * P.resolver_step
    assert worst / INCH == pytest.approx(2.6e-3, rel=0.02)  # Section II: 2.6e-3 in


def test_dynamic_manipulability_smooth_and_stationary_at_nominal():
    degs = np.linspace(-5, 5, 11)
    m = M.build_model(P)
    d = mujoco.MjData(m)
    W = np.zeros((len(degs), len(degs)))
    for i, a in enumerate(degs):
        for j, b in enumerate(degs):
            d.qpos[:] = M.qpos_from_motors(math.radians(a), math.radians(b), P)
            mujoco.mj_forward(m, d)
            W[i, j] = M.manipulability_eq2(*M.mujoco_j0_m0(m, d))
    centre = W[5, 5]
    # Fig. 9: smooth around the nominal pose; here it varies < 1 % over +-5 deg with its minimum
    # (zero rate of change) at the nominal pose
    assert np.ptp(W) / centre < 0.01
    assert W.min() == pytest.approx(centre, rel=1e-9)
    # smooth: a quadratic surface explains it to within 3 % of its (sub-1 %) variation
    A, B = np.meshgrid(degs, degs, indexing="ij")
    X = np.column_stack([np.ones(A.size), A.ravel(), B.ravel(), (A * A).ravel(), (A * B).ravel(), (B * B).ravel()])
    coef, *_ = np.linalg.lstsq(X, W.ravel(), rcond=None)
    assert np.max(np.abs(X @ coef - W.ravel())) < 0.03 * np.ptp(W)


def test_step_on_theta1_leaves_theta4_at_180_deg_fig18():
    sim = RccSim(P)
    q4 = []
    for k in range(400):
        r_t = 2e-3 if k >= 50 else 0.0  # step of the Xt command -> theta1 about -5 deg
        sim.tick(r_t, 0.0, P.paper_tangential_compensator, P.paper_normal_compensator)
        q4.append(sim.data.qpos[2])
        assert sim.closure_violation() < 1e-6  # loop closure: < 1 um, 1 % of the resolver step at the endpoint
    assert math.degrees(sim.data.qpos[0]) == pytest.approx(math.degrees(-2e-3 / P.crank1_length), abs=0.1)
    assert math.degrees(np.max(np.abs(q4))) < 0.02


@pytest.mark.parametrize("field,value", [("tool_mass", -1.0), ("control_period", float("nan")),
                                         ("resolver_bits", 2), ("physics_substeps", 0),
                                         ("endpoint_length", 0.01), ("sh_reading", "relabelled"),
                                         ("sh_reading", None), ("servo_bandwidth", -15.0),
                                         ("normal_sensitivity", 0.0), ("servo_damping_ratio", 0.0)])
def test_bad_params_raise_value_error_naming_field(field, value):
    with pytest.raises(ValueError, match=field):
        RccParams(**{field: value})


def test_sh_reading_fills_s_and_h_and_replace_refills_them():
    from impedance_envs.rcc.params import IN_PER_LBF, SH_READINGS
    for reading, (s_n, s_t, h_n, h_t) in SH_READINGS.items():
        p = P.replace(sh_reading=reading)
        got = np.array([p.normal_sensitivity, p.tangential_sensitivity, p.paper_normal_compensator,
                        p.paper_tangential_compensator]) / IN_PER_LBF
        np.testing.assert_allclose(got, [s_n, s_t, h_n, h_t], rtol=1e-12)
    # an explicit value wins over the reading
    p = RccParams(sh_reading="sum_consistent", normal_sensitivity=1e-3)
    assert p.normal_sensitivity == 1e-3 and p.paper_normal_compensator == pytest.approx(0.194 * IN_PER_LBF)
