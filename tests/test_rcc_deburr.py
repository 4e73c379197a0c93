"""The deburring process of impedance_envs.rcc.deburr: force law (Section III: tangential force
proportional to the removal rate), material removal, stall, and a steady cut through the env."""

import math

import numpy as np
import pytest

from impedance_envs.baselines import RccFixedHBaseline
from impedance_envs.rcc.deburr import DeburrParams, DeburrProcess, Part, initial_surface, part_from_options
from impedance_envs.rcc.envs import RccDeburrEnv

DP = DeburrParams()


def _flat(u=0.2e9, kappa=2.0) -> DeburrProcess:
    return DeburrProcess(DP, Part(burrs=np.zeros((0, 3)), specific_energy=u, force_ratio=kappa,
                                  oscillation=(0.0, 1.0, 0.0), fixture=(0.0, 0.0)))


def test_initial_surface_stock_and_burr():
    part = part_from_options({"burrs": [[5e-3, 2e-3, 0.2e-3]]}, DP)
    x = np.array([-DP.lead_in, 1e-3, 6e-3])
    s0 = initial_surface(x, part, DP)
    d0 = DP.chamfer / (2 * math.sqrt(2))  # 1 mm chamfer -> 0.354 mm volume-equivalent depth
    np.testing.assert_allclose(s0, [0.0, -d0, -(d0 + 0.2e-3)], atol=1e-12)


@pytest.mark.parametrize("depth,vx", [(0.1e-3, 0.0), (0.3e-3, -2e-3), (0.2e-3, 3e-3)])
def test_cutting_force_proportional_to_removal_rate(depth, vx):
    u, kappa = 0.2e9, 2.0
    pr = _flat(u, kappa)
    t = 1.0  # base at x = -lead_in + v_f t = 9 mm, on the flat stock
    xb, yb = pr.base_position(t)
    i = int((xb - pr.x[0]) / DP.cell)
    y = float(pr.s[i + 1]) + depth - yb  # endpoint deflection putting the tool `depth` into the stock
    ft, fn = pr.force(0.0, y, vx, 0.0, t)
    v = DP.feed_speed + vx
    Q = DP.cut_width * depth * v
    assert pr.removal_rate == pytest.approx(Q, rel=1e-9)
    assert -ft == pytest.approx(u / DP.wheel_speed * Q, rel=1e-9)   # F_t = (u / v_s) Q
    assert -fn == pytest.approx(kappa * -ft, rel=1e-12)            # F_n = kappa F_t
    assert float(pr.s[i]) == pytest.approx(yb + y)                  # material below the tool removed


def test_no_force_above_the_surface_and_no_cut_backwards():
    pr = _flat()
    xb, yb = pr.base_position(1.0)
    i = int((xb - pr.x[0]) / DP.cell)
    assert pr.force(0.0, float(pr.s[i + 1]) - yb - 1e-5, 0.0, 0.0, 1.0) == (0.0, 0.0)
    ft, fn = pr.force(0.0, float(pr.s[i + 1]) - yb + 1e-4, -2 * DP.feed_speed, 0.0, 1.001)
    assert ft == 0.0 and fn == 0.0  # moving backwards relative to the part removes nothing


def test_stall_above_tangential_limit_then_rigid_until_restart():
    pr = _flat(u=1e10)  # very hard: the first cut exceeds the stall force
    xb, yb = pr.base_position(1.0)
    i = int((xb - pr.x[0]) / DP.cell)
    y = float(pr.s[i + 1]) + 0.3e-3 - yb
    ft, _ = pr.force(0.0, y, 0.0, 0.0, 1.0)
    assert -ft > DP.stall_force and pr.stalls == 1
    s_before = pr.s.copy()
    ft2, fn2 = pr.force(0.0, y + 1e-5, 0.0, 0.0, 1.0 + 0.5 * DP.restart_time)
    assert pr.stalls == 1 and np.array_equal(pr.s, s_before)  # stalled wheel cuts nothing
    depth = yb + y + 1e-5 - float(pr.s[i + 1])
    assert -fn2 == pytest.approx(DP.part_stiffness * depth, rel=1e-6)
    assert abs(ft2) == pytest.approx(DP.stall_friction * -fn2, rel=1e-9)


def test_bad_deburr_params_raise_naming_field():
    with pytest.raises(ValueError, match="feed_speed"):
        DeburrParams(feed_speed=0.0)
    with pytest.raises(ValueError, match="burr_thickness_range"):
        DeburrParams(burr_thickness_range=(1.0, 0.0))
    with pytest.raises(ValueError, match="burrs"):
        part_from_options({"burrs": [[0.0, -1.0, 0.0]]}, DP)


def test_steady_cut_of_a_plain_part_lands_on_the_line():
    # nominal hardness, no burrs, no robot error: r_n = (S_n + H_n) F_nom should put the tool on the
    # commanded line once the cut is steady
    env = RccDeburrEnv(deburr_params=DeburrParams(pass_length=8e-3))
    obs, _ = env.reset(options={"burrs": np.zeros((0, 3))})  # a plain part, mid-range process
    pol = RccFixedHBaseline(env)
    while True:
        obs, _, term, trunc, info = env.step(pol.predict(obs)[0])
        if term or trunc:
            break
    assert info["metrics"]["completed"] and info["metrics"]["stalls"] == 0
    x, s = env.process.x, env.process.s
    steady = (x > 3e-3) & (x < 7e-3)
    assert np.median(np.abs(s[steady])) < 0.3 * env.dp.tolerance
    # the stock was removed: the raw edge was 0.354 mm above the line
    assert np.all(np.abs(s[steady]) < env.dp.tolerance)


def test_normal_compliance_compensates_robot_oscillation():
    # Section III / Fig. 6: a large normal compliance at the robot oscillation frequency keeps the
    # cut from copying the oscillation (y_tool ~ (K y_b + c y_m) / (K + c), K = 1/(S_n + H_n))
    env = RccDeburrEnv()
    out = {}
    for name, h_n in (("stiff", 0.0), ("compliant", 3.9e-3)):
        obs, _ = env.reset(options={"oscillation": (1e-4, 1.0, 0.3)})
        a = env.h_to_action(h_n, env.params.paper_tangential_compensator, 200.0)
        assert env.action_to_h(a)[0] == pytest.approx(h_n, rel=1e-6)
        while True:
            obs, _, term, trunc, info = env.step(a)
            if term or trunc:
                break
        out[name] = info["metrics"]["oscillation_transmission"]
    assert 0.5 < out["stiff"] < 0.9
    assert out["compliant"] < 0.75 * out["stiff"]
