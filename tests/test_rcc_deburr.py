"""The deburring process of impedance_envs.rcc.deburr: the grinding law at handbook energies, the
implicit contact (plunging costs force), the air-motor spindle (torque-speed line, stall), input
validation, and a steady cut through the env."""

import math

import numpy as np
import pytest

from impedance_envs.baselines import RccFixedHBaseline
from impedance_envs.rcc import deburr as rcc_deburr
from impedance_envs.rcc.deburr import (DeburrParams, DeburrProcess, Part, grinding_forces, initial_surface,
                                       part_from_options)
from impedance_envs.rcc.envs import RccDeburrEnv

DP = DeburrParams()
DT = 1.0e-3


def _part(burrs=(), u=30e9, kappa=2.0) -> Part:
    return Part(burrs=np.array(burrs, dtype=float).reshape(-1, 3), specific_energy=u, force_ratio=kappa,
                oscillation=(0.0, 1.0, 0.0), fixture=(0.0, 0.0))


def _drive(pr: DeburrProcess, path, t0: float, n: int):
    """Call the process force law n physics steps along a tool path (x_tool(t), y_tool(t)) in the
    part frame; returns the forces on the tool and the spindle speeds."""
    out = []
    for k in range(n):
        t = t0 + k * DT
        xb, yb = pr.base_position(t)
        xt, yt = path(t)
        out.append((*pr.force(xt - xb, yt - yb, 0.0, 0.0, t), pr.omega, pr.removal_rate))
    return np.array(out)


def _steady_cut(pr: DeburrProcess, y: float = 0.0, x_end: float = 10e-3):
    """Traverse at the feed speed at the level y until the wheel front reaches x_end."""
    t_end = (x_end + DP.lead_in) / DP.feed_speed
    return _drive(pr, lambda t: (-DP.lead_in + DP.feed_speed * t, y), 0.0, int(round(t_end / DT)))


def test_initial_surface_apex_and_burr():
    part = part_from_options({"burrs": [[5e-3, 2e-3, 0.2e-3]]}, DP)
    x = np.array([1e-3, 6e-3])
    a = DP.chamfer / math.sqrt(2)  # apex of the 0.25 mm edge break: 0.177 mm before the line
    np.testing.assert_allclose(initial_surface(x, part, DP), [-a, -(a + 0.2e-3)], atol=1e-12)
    assert DP.stock_area == pytest.approx(0.5 * 0.25e-3 ** 2)  # 0.031 mm^2


def test_grinding_law_is_the_specific_energy_definition():
    # u = P / Q with P = F_t v_s (Malkin & Guo): 30 J/mm^3 removing 0.3 mm^3/s at 18.85 m/s
    ft, fn = grinding_forces(30e9, 0.3e-9, 18.85, 2.0)
    assert ft * 18.85 == pytest.approx(30e9 * 0.3e-9) and fn == pytest.approx(2 * ft)


@pytest.mark.parametrize("height", [0.0, 0.125e-3, 0.25e-3])
def test_steady_cut_force_at_handbook_energy_in_device_range(height):
    # a long burr of constant-ish height: the cut at the line settles where F_n = kappa u v A / v_s
    # with the cut pulled back by e = F_n / k_c (eq. 4) and v_s = omega R from the spindle state
    u, kappa = 30e9, 2.0
    pr = DeburrProcess(DP, _part([[-0.2, 0.4, height]] if height else [], u, kappa), dt=DT)
    out = _steady_cut(pr)
    ft, fn, omega = -out[-1, 0], -out[-1, 1], out[-1, 2]
    assert out[-50:, 1].std() < 2e-3 * fn  # steady
    x_tool = pr.tool[0]
    h_burr = height * math.sin(math.pi * (x_tool + 0.2) / 0.4)
    e = fn / DP.contact_stiffness
    area = (DP.chamfer / math.sqrt(2) - e) ** 2 + DP.burr_width * h_burr
    expected = grinding_forces(u, DP.feed_speed * area, omega * DP.wheel_radius, kappa)[1]
    assert fn == pytest.approx(expected, rel=0.01)
    assert ft == pytest.approx(fn / kappa, rel=1e-9)
    # handbook energy, no scaling: the nominal burr (0.125 mm) needs 1-3 N, the plain edge about 1 N
    if height == 0.125e-3:
        assert fn == pytest.approx(2.0, abs=1.0)
    assert 0.8 < fn < 3.0
    # the cut surface sits e behind the wheel front
    i = int(round((x_tool - 2e-3) / DP.cell))
    assert pr.s[i] == pytest.approx(-e, abs=2e-6)


def test_plunge_costs_force_and_hard_contact_is_the_contact_stiffness():
    pr = DeburrProcess(DP, _part(), dt=DT)
    _steady_cut(pr, x_end=8e-3)
    x_stop = pr.tool[0]
    f_before = pr.forces[1]  # (F_t, F_n) magnitudes
    # stop along the edge and plunge at 1 mm/s for 0.1 s: zero relative tangential speed
    t0 = (x_stop + DP.lead_in) / DP.feed_speed
    out = _drive(pr, lambda t: (x_stop, 1e-3 * (t - t0)), t0, 100)
    fn = -out[:, 1]
    assert np.all(fn[20:] > 0.5)  # a 1 mm/s plunge costs more than half a newton throughout
    # the law holds at every step: F_n = kappa u Q / v_s with Q the removal rate of the step and v_s
    # from the spindle speed the step started with
    q, omega = out[20:, 3], out[19:-1, 2]
    fn_law = np.array([grinding_forces(30e9, qi, wi * DP.wheel_radius, 2.0)[1]
                       for qi, wi in zip(q, omega, strict=True)])
    np.testing.assert_allclose(fn[20:], fn_law, rtol=1e-6)
    # the gouge it leaves: the material under the wheel front is 0.1 mm (minus e) past the line
    i = int(round(x_stop / DP.cell))
    assert pr.s[i] == pytest.approx(0.099e-3 - fn[-1] / DP.contact_stiffness, abs=2e-6)
    assert f_before > 0.5
    # a part too hard to cut is the contact spring k_c (the apex still yields a few nm: its
    # cross-section is quadratic in the depth, eq. (1))
    hard = DeburrProcess(DP, _part(u=1e20), dt=DT)
    _, fn_h = hard.force(5e-3 + DP.lead_in, -DP.chamfer / math.sqrt(2) + 10e-6, 0.0, 0.0, 0.0)
    assert -fn_h == pytest.approx(DP.contact_stiffness * 10e-6, rel=1e-3)


def test_spindle_follows_torque_speed_line_and_stalls_when_load_exceeds_stall_torque():
    pr = DeburrProcess(DP, _part(), dt=DT)
    out = _steady_cut(pr)
    ft, omega = -out[-1, 0], out[-1, 2]
    # J dw/dt = T_s (1 - w / w_f) - F_t R at steady state: w = w_f (1 - F_t R / T_s)
    line = DP.free_speed * (1 - ft * DP.wheel_radius / DP.spindle_stall_torque)
    assert omega == pytest.approx(line, rel=1e-3)
    assert 0.95 < omega / DP.free_speed < 0.99 and pr.stalls == 0
    # a deep gouge into a part that does not yield: load torque F_t R above T_s -> stall
    hard = DeburrProcess(DP, _part(u=1e20, kappa=2.0), dt=DT)
    apex = -DP.chamfer / math.sqrt(2)
    need = DP.spindle_stall_torque / DP.wheel_radius * 2.0 / DP.contact_stiffness  # interference at T_s
    seq = _drive(hard, lambda t: (5e-3, apex + 1.5 * need), 0.0, 300)
    assert hard.stalls == 1 and hard.stalled and seq[-1, 2] == 0.0
    s_stalled = hard.s.copy()
    seq = _drive(hard, lambda t: (5e-3, apex + 1.5 * need), 0.3, 20)
    assert np.array_equal(hard.s, s_stalled) and np.all(seq[:, 3] == 0.0)  # a stalled wheel removes nothing
    assert -seq[-1, 1] == pytest.approx(DP.contact_stiffness * (apex + 1.5 * need - s_stalled[250]), rel=1e-9)
    # below the stall torque (interference at half of it) the spindle restarts onto the line
    seq = _drive(hard, lambda t: (5e-3, apex + 0.5 * need), 0.32, 300)
    assert not hard.stalled and seq[-1, 2] == pytest.approx(0.5 * DP.free_speed, rel=1e-3)
    assert hard.stalls == 1


@pytest.mark.parametrize("field,kwargs", [
    ("feed_speed", {"feed_speed": 0.0}),
    ("burr_height_range", {"burr_height_range": (1.0, 0.0)}),
    ("specific_energy_range", {"specific_energy_range": (0.0, 1e9)}),
    ("force_ratio_range", {"force_ratio_range": (-1.0, 2.0)}),
    ("burr_height_range", {"burr_height_range": (-1e-3, 0.0)}),
    ("burr_length_range", {"burr_length_range": (0.0, 1e-3)}),
    ("burr_gap_range", {"burr_gap_range": (-1e-3, 1e-3)}),
    ("oscillation_amplitude_range", {"oscillation_amplitude_range": (-1e-4, 0.0)}),
    ("oscillation_frequency_range", {"oscillation_frequency_range": (0.0, 1.0)}),
    ("cell", {"cell": 1e-12}),            # was a 745 GiB MemoryError
    ("cell", {"cell": 1e-3}),             # coarser than the wheel
    ("burr_length_range", {"burr_length_range": (0, 0), "burr_gap_range": (0, 0)}),  # was a hang
    ("lead_in", {"lead_in": 1e-3}),
    ("fixture_slope_range", {"fixture_slope_range": (0.0, math.inf)}),
    ("specific_energy_range", {"specific_energy_range": (1e9,)}),
    ("stall", {"spindle_stall_torque": -1.0}),
    ("force_ratio_range", {"force_ratio_range": (1e-300, 1e-300)}),  # F_t = 1e300 F_n
    ("chamfer", {"chamfer": 1e-300}), ("chamfer", {"chamfer": 1e300}),
    ("burr_height_range", {"burr_height_range": (0.0, 1e300)}),
    ("program_ramp", {"program_ramp": 0.0}), ("exit_ramp", {"exit_ramp": -1e-3}),
    ("exit_ramp", {"exit_ramp": math.nan}),
])
def test_bad_deburr_params_raise_naming_field(field, kwargs):
    with pytest.raises(ValueError, match=field):
        DeburrParams(**kwargs)


@pytest.mark.parametrize("key,value", [
    ("burrs", [[0.0, -1.0, 0.0]]), ("burrs", [[0.0, 1.0]]), ("burrs", [[0.0, 1.0, math.nan]]),
    ("fixture", (math.nan, 0.0)), ("fixture", (0.0,)), ("fixture", (0.0, 0.0, 0.0)),
    ("oscillation", (math.nan, 1.0, 0.0)), ("oscillation", (1e-3, math.inf, 0.0)), ("oscillation", (1e-3, 1.0)),
    ("force_ratio", math.inf), ("force_ratio", 0.0), ("force_ratio", 1e-300), ("specific_energy", -1.0),
    ("specific_energy", "hard"),
])
def test_bad_part_options_raise_naming_key(key, value):
    with pytest.raises(ValueError, match=key):
        part_from_options({key: value}, DP)


@pytest.mark.parametrize("x,scale", [
    (-1e-3, 0.0), (0.0, 0.0), (0.125e-3, 0.25), (0.5e-3, 1.0), (8e-3, 1.0),  # ramp in over 0.5 mm
    (DP.pass_length - 0.25e-3, 0.5), (DP.pass_length - 1e-9, 2e-6), (DP.pass_length, 0.0), (0.02, 0.0),  # out
])
def test_program_scale_ramps_the_normal_command_with_the_wheel_position(x, scale):
    """The robot program's scale of r_n (DeburrParams.program_ramp, exit_ramp = 0.5 mm): linear in the wheel
    front's position x over the first and last 0.5 mm of the edge, 1 between, 0 off the part."""
    pr = DeburrProcess(DP, _part())
    pr._st[rcc_deburr.S_TOOL_X] = x
    assert pr.program_scale() == pytest.approx(scale, rel=1e-9, abs=1e-15)


def test_the_program_updates_r_n_every_control_period_whatever_the_frame_skip():
    """The simulator scales r_n by the program at the start of every 1 ms period (as a robot controller
    would), so the agent's period does not turn the ramp-in into a staircase of force steps: with the tuned
    H a pass runs the same periods at frame_skip 1, 2 and 10 -- the same peak normal force and surface.
    With the program held for each 10 ms step instead, the peak was 2.2-3.3 N against 1.1-1.3 N at
    frame_skip 1 (six parts, measured 2026-12-17; issue 9's closing note)."""
    from impedance_envs.baselines import TunedFixedBaseline

    peaks = {}
    for fs in (1, 2, 10):
        env = RccDeburrEnv(frame_skip=fs)
        policy = TunedFixedBaseline(env, env_id="impedance_envs/RccDeburr-v0")
        obs, _ = env.reset(options={"part_seed": 3})
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(policy.predict(obs, deterministic=True)[0])
            done = term or trunc
        peaks[fs] = info["metrics"]["peak_normal_force"], info["metrics"]["surface_error_rms"]
    assert 0.5 < peaks[1][0] < 2.0
    assert peaks[10] == peaks[2] == peaks[1]


def test_steady_cut_of_a_plain_part_lands_near_the_line():
    # nominal hardness, no burrs, no robot error, the paper's fixed H: the program's preload r_n = 2 mm
    # sets F_n = r_n / (S_n + H_n) (eq. (10): the cut is far stiffer than the device), 0.90 N, which
    # cuts a mid-range part to within a few hundredths of a millimetre of the line
    env = RccDeburrEnv(deburr_params=DeburrParams(pass_length=8e-3))
    obs, _ = env.reset(options={"burrs": np.zeros((0, 3))})  # a plain part, mid-range process
    pol = RccFixedHBaseline(env)
    f_steady = []
    while True:
        obs, _, term, trunc, info = env.step(pol.predict(obs)[0])
        if 3e-3 < env.process.tool[0] < 6e-3:
            f_steady.append(env.process.forces[1])
        if term or trunc:
            break
    m = info["metrics"]
    assert m["completed"] and m["stalls"] == 0 and not m["diverged"]
    x, s = env.process.x, env.process.s
    steady = (x > 3e-3) & (x < 6e-3)
    assert np.all(np.abs(s[steady]) < 0.3 * env.dp.tolerance)
    assert m["success"] and m["within_tolerance"] == 1.0
    expected = env.dp.normal_preload / (env._s_n + env.params.paper_normal_compensator)
    assert np.median(f_steady) == pytest.approx(expected, rel=0.03)


def test_compliant_cut_does_not_copy_the_robot_oscillation():
    # Section III: a compliant end effector compensates the robot's oscillation. The device (S_n + H_n
    # ~ 2e-3 m/N) is far softer than the cut (~2e4 N/m), so the tool follows the part: a 0.1 mm,
    # 1 Hz oscillation of the base leaves well under 10 % of itself on the edge (a rigid tool: 100 %)
    env = RccDeburrEnv()
    env.reset(options={"oscillation": (1e-4, 1.0, 0.3)})
    pol = RccFixedHBaseline(env)
    while True:
        _, _, term, trunc, info = env.step(pol.predict(np.zeros(12, np.float32))[0])
        if term or trunc:
            break
    assert info["metrics"]["oscillation_transmission"] < 0.1
    assert info["metrics"]["success"]


@pytest.mark.slow
def test_best_constant_h_meets_the_tolerance_more_often_than_the_papers_fixed_h():
    # eval/deburr_h_search.py on its 32 training parts (part seeds 1000-1031): the best grid point,
    # H_n = 0.35 of the projected bound (8.65e-4 m/N), H_t = 0, succeeds on all 32; the paper's fixed
    # H (1.108e-3 m/N: 10 % less force) leaves three hard parts (u = 36-39 J/mm^3) short of the line
    from eval.deburr_h_search import fixed_h_action, play
    env = RccDeburrEnv()
    seeds = range(1000, 1032)
    best = env.h_to_action(0.35 * env.h_max[0], 0.0, 200.0)
    n_best = sum(play(env, best, s)["success"] for s in seeds)
    n_fixed = sum(play(env, fixed_h_action(env), s)["success"] for s in seeds)
    assert n_best >= 31 and n_fixed <= 30 and n_best > n_fixed
