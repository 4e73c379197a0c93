"""The experiments of Kazerooni (1988) Section VI on the simulated device, and the claims table built
from them.

Experiments (shared by the tests and the reproduction script):

* :func:`measure_response` -- G and S by sinusoidal command / rotating mass (Figs. 12-15);
* :func:`g_bandwidth` -- the -3 dB frequency of the simulated G, found by bisection on frequency;
* :func:`contact_run`, :func:`contact_is_stable`, :func:`stability_boundary` -- pressing the tool into a
  spring wall and the largest stable constant H (Section V);
* :func:`edge_run` -- Figs. 16-17: the whole end effector moves 0.5 in beyond the edge of a part with
  r = 0 (the wall moves into the endpoint in the housing frame), so the linkage itself deflects 0.5 in.

Claims: every ``claim_*`` function simulates the device with the given :class:`RccParams` and returns a
:class:`ClaimRow` (claim, paper value, simulated value, tolerance with its justification, verdict and
kind). ``kind`` is ``"reproduced"`` when the simulated value emerges from the paper's hardware and
design procedure and is compared with a number the paper prints, ``"design input"`` when the value is
set by the design (the row then shows that the simulator realises it, and is not counted as
reproduced). :data:`CLAIMS` lists them as :class:`~impedance_envs.claims.Claim` (the axis bound as a keyword
argument, the known non-reproductions with their reason in ``xfail``); the rows, summary and table writer
are those of :mod:`impedance_envs.claims`, shared with the gripper. :func:`sh_reading_scorecard` counts the
printed numbers of Section VI each reading of its S/H sentences keeps (``params.py`` docstring).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from impedance_envs.claims import DESIGN_INPUT, REPRODUCED, Claim, ClaimRow, claims_by_id
from impedance_envs.rcc import control as C
from impedance_envs.rcc import model as M
from impedance_envs.rcc import sim as S
from impedance_envs.rcc.params import (
    DEFAULT_PARAMS,
    IN_PER_LBF,
    INCH,
    LBF,
    SH_READINGS,
    RccParams,
)

AXES = ("tangential (Xt)", "normal (Xn)")
#: Stiffness of the "hard environment" / "stiff wall" of Sections VI-B1, VI-B2 [N/m] (*assumption*: the
#: paper gives none; 571 lbf/in, the part edge seen through tool and fixture). 1/E is 0.7 % of the
#: Fig. 16 compliance 0.25 in/lbf. Stiffer walls need a smaller physics step (semi-implicit Euler at
#: 1 ms resolves E < ~1e6 N/m on the normal axis).
STIFF_WALL = 1.0e5
#: Walls of the stability sweep [N/m]: compliant (1e3) to the stiffest the 1 ms step resolves (3e5).
SWEEP_E = tuple(float(e) for e in np.geomspace(1e3, 3e5, 12))
#: Relative tolerance on the 15 Hz bandwidth: the paper gives one round figure read off a log-frequency
#: plot (Fig. 12, "frequencies within 15 Hz"); +-20 % is +-0.08 decade on that axis.
BANDWIDTH_TOL = 0.20


# ---------------------------------------------------------------------------------------------
# Experiments
# ---------------------------------------------------------------------------------------------

def contact_run(params: RccParams, stiffness: float, h: float, axis: int = 1, preload: float = 2e-4,
                duration: float = 0.4, other_h: float | None = None, command=None,
                quantize: bool = True) -> dict:
    """Press the tool into a :class:`~impedance_envs.rcc.sim.SpringWall` of stiffness E [N/m]
    along ``axis`` with the command r = ``preload`` [m] beyond the wall (the wall face at the nominal
    endpoint) and constant H = ``h`` [m/N] along that axis (``other_h`` on the other axis, default the
    paper's). Returns time series of the measured force and the endpoint."""
    wall = S.SpringWall(stiffness, 0.0, axis=axis, side=1)
    sim = S.RccSim(params, wall, quantize=quantize)
    if other_h is None:
        other_h = params.paper_tangential_compensator if axis == 1 else params.paper_normal_compensator
    hs = (h, other_h) if axis == 0 else (other_h, h)
    n = round(duration / params.control_period)
    F = np.zeros((n, 2))
    X = np.zeros((n, 2))
    for k in range(n):
        r = preload if command is None else command(k * params.control_period)
        rs = (r, 0.0) if axis == 0 else (0.0, r)
        sim.tick(rs[0], rs[1], hs[0], hs[1])
        F[k] = sim.measured_force()
        X[k] = sim.endpoint()
        if sim.diverged:
            F[k + 1:] = np.nan
            X[k + 1:] = np.nan
            break
    return {"t": np.arange(1, n + 1) * params.control_period, "F": F, "X": X, "diverged": sim.diverged,
            "closure_violation": sim.closure_violation(), "sim": sim}


def contact_is_stable(params: RccParams, stiffness: float, h: float, axis: int = 1,
                      preload: float = 2e-4, duration: float = 0.6) -> bool:
    """Stability of the contact loop in simulation (sensors not quantized, so only the loop itself
    can oscillate): the command ramps ``preload`` beyond the wall in 50 ms and holds. Stable when the
    force over the last quarter of the run stays positive (no separation) and its ripple (peak to
    peak) is either below 0.1 % of the mean or smaller than over the quarter before (decaying)."""
    ramp = 0.05
    out = contact_run(params, stiffness, h, axis, preload, duration, quantize=False,
                      command=lambda t: preload * min(t / ramp, 1.0))
    if out["diverged"]:
        return False
    f = out["F"][:, axis]
    n = len(f)
    early, late = f[n // 2: 3 * n // 4], f[3 * n // 4:]
    mean = float(np.mean(late))
    if not (mean > 0 and np.min(late) > 0):
        return False
    return bool(np.ptp(late) < 1e-3 * mean or np.ptp(late) < 0.8 * np.ptp(early))


def stability_boundary(params: RccParams, stiffness: float, axis: int = 1, h_lo: float = 0.0,
                       h_hi: float = 0.1, iterations: int = 8, duration: float = 0.6) -> float:
    """Largest stable constant H [m/N] found by geometric bisection between h_lo (stable) and h_hi."""
    lo = max(h_lo, 1e-7)
    hi = h_hi
    if contact_is_stable(params, stiffness, hi, axis, duration=duration):
        return hi
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        if contact_is_stable(params, stiffness, mid, axis, duration=duration):
            lo = mid
        else:
            hi = mid
    return math.sqrt(lo * hi)


class SinusoidalForce(S.Environment):
    """The eccentric rotating mass of Fig. 13: a sinusoidal force on the tool along ``axis``."""

    def __init__(self, amplitude: float, frequency: float, axis: int):
        self.amplitude, self.omega, self.axis = amplitude, 2 * math.pi * frequency, axis

    def force(self, x, y, vx, vy, t):
        f = self.amplitude * math.sin(self.omega * t)
        return (0.0, f) if self.axis else (f, 0.0)


def measure_response(params: RccParams, axis: int, frequency: float, kind: str = "G",
                     h: tuple[float, float] = (0.0, 0.0), amplitude: float | None = None,
                     periods: int = 6, settle_periods: int = 2, quantize: bool = True) -> complex:
    """Measured frequency response of one direction from the simulator (lock-in over whole periods).

    kind "G": sinusoidal command r (Fig. 12), returns X/r. kind "S": sinusoidal force on the tool
    from the rotating mass of Fig. 13, returns X / (force on the tool) with the given H (H = 0 gives
    S, Fig. 14; the paper's H gives the endpoint admittance of Fig. 15)."""
    if kind not in ("G", "S"):
        raise ValueError(f"kind must be 'G' or 'S', got {kind!r}")
    w = 2 * math.pi * frequency
    if kind == "G":
        amp = 1e-3 if amplitude is None else amplitude
        sim = S.RccSim(params, quantize=quantize)
    else:
        amp = 0.25 if amplitude is None else amplitude
        sim = S.RccSim(params, SinusoidalForce(amp, frequency, axis), quantize=quantize)
    T = params.control_period
    n_settle = round(settle_periods / frequency / T)
    n = round(periods / frequency / T)
    acc = 0j
    for k in range(n_settle + n):
        t = k * T
        r = amp * math.sin(w * t) if kind == "G" else 0.0
        rs = (r, 0.0) if axis == 0 else (0.0, r)
        sim.tick(rs[0], rs[1], h[0], h[1])
        if k >= n_settle:
            # the state after the tick is at time t + T; the force of step k acted at its start
            acc += sim.endpoint()[axis] * np.exp(-1j * w * (t + T))
    if sim.diverged:
        raise RuntimeError(f"simulation diverged measuring {kind} on axis {axis} at {frequency} Hz")
    x = 2 * acc / n
    # the input sin(w t) has phasor -j: response = x / (-j amp)
    return complex(x / (-1j * amp))


def g_bandwidth(params: RccParams, axis: int, f_lo: float = 3.0, f_hi: float = 80.0,
                iterations: int = 9) -> float:
    """-3 dB frequency [Hz] of the simulated G (sinusoidal commands, Fig. 12): geometric bisection on
    frequency for |G| = 1/sqrt(2), between f_lo (|G| above) and f_hi (below). 9 iterations resolve
    the 27x bracket to 0.7 %. G has a resonant peak below its -3 dB frequency, so |G| crosses 1/sqrt(2)
    once in the bracket."""
    lo, hi = f_lo, f_hi
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        if abs(measure_response(params, axis, mid, "G", periods=4, settle_periods=2)) >= 1 / math.sqrt(2):
            lo = mid
        else:
            hi = mid
    return math.sqrt(lo * hi)


class MovingWall(S.Environment):
    """A frictionless spring wall along ``axis`` whose face starts at the nominal endpoint and moves
    ``travel`` [m] into it (towards -axis) over ``ramp`` [s] on a cosine profile, then holds: the
    housing of the end effector, carried by the robot, moving ``travel`` beyond the edge of a part
    (Figs. 8, 16, 17), seen in the housing frame. The frame's acceleration (at most
    pi^2 travel / (2 ramp^2)) is neglected: 0.06 m/s^2 for 0.5 in in 1 s, 0.02 N on the 0.3 kg tool
    and links against the 9 N of Fig. 16."""

    def __init__(self, stiffness: float, travel: float, ramp: float, axis: int):
        self.stiffness, self.travel, self.ramp, self.axis = stiffness, travel, ramp, axis

    def face(self, t: float) -> float:
        s = min(max(t / self.ramp, 0.0), 1.0)
        return -self.travel * 0.5 * (1.0 - math.cos(math.pi * s))

    def force(self, x, y, vx, vy, t):
        pen = (y if self.axis else x) - self.face(t)  # the wall fills axis >= face, pushes towards -axis
        f = -self.stiffness * pen if pen > 0.0 else 0.0
        return (0.0, f) if self.axis else (f, 0.0)


def figs16_17_compensator(params: RccParams, axis: int) -> float:
    """H [m/N] of the Figs. 16-17 controller: (S + H)^-1 = K (Section VI-B1's design rule, (10)) for
    Kt = 0.32, Kn = 4.0 lbf/in (Section VI-B2), with S the in-band sensitivity of the reading."""
    gains = C.design_gains(params)
    k = params.fig16_normal_stiffness if axis == 1 else params.fig16_tangential_stiffness
    return C.compensator_for_force(gains, axis, 1.0, k)


def edge_run(params: RccParams, axis: int, travel: float = 0.5 * INCH, stiffness: float = STIFF_WALL,
             ramp: float = 1.0, hold: float = 0.5, other_h: float | None = None) -> dict:
    """Figs. 16 (axis 1) and 17 (axis 0): r = 0, H of :func:`figs16_17_compensator` on both axes (or
    ``other_h`` [m/N] on the axis not pushed), the end effector moved ``travel`` beyond the edge
    (:class:`MovingWall`). The linkage deflects by about
    ``travel`` (0.5 in: 17 deg of theta4 or 32 deg of theta1, beyond the +-5 deg design range), so
    the divergence flag is raised to 60 deg of motor angle. Returns time series and the final force."""
    wall = MovingWall(stiffness, travel, ramp, axis)
    sim = S.RccSim(params, wall, motor_limit=math.radians(60.0))
    h = [figs16_17_compensator(params, 0), figs16_17_compensator(params, 1)]
    if other_h is not None:
        h[1 - axis] = other_h
    n = round((ramp + hold) / params.control_period)
    F = np.full((n, 2), np.nan)
    X = np.full((n, 2), np.nan)
    for k in range(n):
        sim.tick(0.0, 0.0, h[0], h[1])
        if sim.diverged:
            break
        F[k] = sim.measured_force()
        X[k] = sim.endpoint()
    # the sensor reads the force of the tool on the wall: along +axis. Settled force: the mean over
    # the last 0.3 s of the hold, with its peak-to-peak ripple
    tail = F[-round(0.3 / params.control_period):]
    ok = not sim.diverged
    return {"t": np.arange(1, n + 1) * params.control_period, "F": F, "X": X, "h": tuple(h), "diverged": sim.diverged,
            "final": float(np.mean(tail[:, axis])) if ok else math.nan,
            "ripple": float(np.ptp(tail[:, axis])) if ok else math.nan,
            "other_max": float(np.max(np.abs(F[:, 1 - axis]))) if ok else math.nan}


# ---------------------------------------------------------------------------------------------
# Claim rows
# ---------------------------------------------------------------------------------------------

def _posed(p: RccParams, d1: float, d4: float):
    m = M.build_model(p)
    d = mujoco.MjData(m)
    d.qpos[:] = M.qpos_from_motors(d1, d4, p)
    mujoco.mj_forward(m, d)
    return m, d


def _endpoint(m, d) -> np.ndarray:
    return d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "endpoint")][:2].copy()


def claim_l5(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    m, d = _posed(p, 0.0, 0.0)
    e = _endpoint(m, d) / INCH
    viol = M.closure_violation(m, d)
    return ClaimRow("l5 from Watt's condition (4); MuJoCo linkage closes at the Fig. 8 pose", "(4)",
                    f"l5 = {p.l5 / INCH:.3f} in; endpoint ({e[0]:.3f}, {e[1]:.3f}) in, closure {viol:.0e} m",
                    "closure < 1e-12 m (the pose is exact)", viol < 1e-12, DESIGN_INPUT, "Sec. IV, eq. (4)")


def claim_l0(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    l0 = float(np.hypot(*M.motor2_position(p))) / INCH
    return ClaimRow("motor axes distance l0 from the printed link lengths at the Fig. 8 pose", "3 in",
                    f"{l0:.4f} in", "0.005 in: four lengths printed to 1e-3 in", abs(l0 - 3.0) < 0.005,
                    REPRODUCED, "Sec. IV")


def claim_j0_m0(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    m, d = _posed(p, 0.0, 0.0)
    J0, M0 = M.mujoco_j0_m0(m, d)
    Ja, Ma = M.jacobian_a1(M.NOMINAL_THETA, p), M.mass_matrix_a2(M.NOMINAL_THETA, p)
    ok = (np.allclose(J0, Ja, rtol=1e-9, atol=1e-12) and np.allclose(M0, Ma, rtol=1e-9, atol=1e-14)
          and abs(J0[0, 1]) + abs(J0[1, 0]) < 1e-12 and abs(M0[0, 1]) < 1e-9 * M0[0, 0])
    return ClaimRow("J0, M0 of the MuJoCo linkage at the nominal pose: diagonal and equal to (A1), (A2)",
                    "diagonal", f"J0 = diag({J0[0, 0] / INCH:.4f}, {J0[1, 1] / INCH:.4f}) in/rad, "
                    f"|M0_12|/M0_11 = {abs(M0[0, 1]) / M0[0, 0]:.0e}",
                    "1e-9 rel. (two independent computations of the same quantity)", bool(ok),
                    REPRODUCED, "Sec. IV, (A1), (A2)")


def claim_theta4_5deg(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    e0 = _endpoint(*_posed(p, 0.0, 0.0))
    dn = max(abs(_endpoint(*_posed(p, 0.0, s * math.radians(5)))[1] - e0[1]) for s in (1, -1)) / INCH
    return ClaimRow("5 deg of theta4 moves the endpoint along Xn (MuJoCo)", "0.15 in", f"{dn:.4f} in",
                    "0.005 in: printed to two decimals", abs(dn - 0.15) < 0.005, REPRODUCED, "Sec. IV")


def claim_resolution(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    J0, _ = M.mujoco_j0_m0(*_posed(p, 0.0, 0.0))
    res = float(np.max(np.abs(np.diag(J0)))) * p.resolver_step / INCH
    return ClaimRow("endpoint resolution of the 12-bit resolvers (worst axis, MuJoCo J0)", "2.6e-3 in",
                    f"{res:.3e} in", "2 %: printed to two significant digits", abs(res / 2.6e-3 - 1) < 0.02,
                    REPRODUCED, "Sec. II")


def claim_straight_line(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    alphas = np.radians(np.linspace(-5, 5, 21))
    e0 = _endpoint(*_posed(p, 0.0, 0.0))
    dev = max(abs(_endpoint(*_posed(p, a, 0.0))[1] - e0[1]) for a in alphas) / INCH
    # what (3) predicts at 5 deg for an l5 10 % off (4): the size of error this row must detect
    ref = abs(M.straight_line_deviation_eq3(math.radians(5), p.replace(endpoint_length=1.1 * p.l5))) / INCH
    return ClaimRow("endpoint stays on Xt over +-5 deg of theta1 (MuJoCo trajectory)", "delta e = 0 (3), (4)",
                    f"max |delta Xn| = {dev:.1e} in", f"{0.1 * ref:.1e} in: a tenth of what (3) gives for l5 "
                    "10 % off (4)", dev < 0.1 * ref, REPRODUCED, "Sec. IV, eqs. (3)-(4)")


def claim_manipulability(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    degs = np.linspace(-5, 5, 11)
    m = M.build_model(p)
    d = mujoco.MjData(m)
    W = np.zeros((11, 11))
    for i, a in enumerate(degs):
        for j, b in enumerate(degs):
            d.qpos[:] = M.qpos_from_motors(math.radians(a), math.radians(b), p)
            mujoco.mj_forward(m, d)
            W[i, j] = M.manipulability_eq2(*M.mujoco_j0_m0(m, d))
    at = np.unravel_index(np.argmin(W), W.shape)
    return ClaimRow("dynamic manipulability (2) stationary (minimum) at the nominal pose (Fig. 9)",
                    "minimum rate of change at nominal", f"minimum at ({degs[at[0]]:+.0f}, {degs[at[1]]:+.0f}) deg;"
                    f" varies {100 * np.ptp(W) / W[5, 5]:.2f} % over +-5 deg", "exact (1 deg grid)",
                    at == (5, 5), REPRODUCED, "Sec. IV, eq. (2), Fig. 9")


def claim_g_bandwidth(p: RccParams = DEFAULT_PARAMS, axis: int = 1) -> ClaimRow:
    bw = g_bandwidth(p, axis)
    g = C.design_gains(p)
    return ClaimRow(f"-3 dB bandwidth of G, {AXES[axis]} (simulated sine sweep, kp from S, zeta = "
                    f"{p.servo_damping_ratio:g})", "15 Hz",
                    f"{bw:.1f} Hz (kp = {g.kp[axis]:.3f} N m/rad)",
                    f"{100 * BANDWIDTH_TOL:.0f} %: one round figure read off log-frequency Fig. 12",
                    abs(bw / 15.0 - 1) <= BANDWIDTH_TOL, REPRODUCED, "Abstract, Sec. II, Fig. 12")


def _printed(axis: int, which: int) -> float:
    """Section VI's printed value [in/lbf] for an axis (0 = t, 1 = n): which 0 = S, 1 = H, 2 = S + H
    (S + H as printed: 0.39 normal, 0.7 tangential)."""
    printed = SH_READINGS["printed_axes"]  # the S and H sentences as printed
    s = (printed[1], printed[0])[axis]
    h = (printed[3], printed[2])[axis]
    return (s, h, (0.7, 0.39)[axis])[which]


def claim_s_in_band(p: RccParams = DEFAULT_PARAMS, axis: int = 1) -> ClaimRow:
    s = abs(measure_response(p, axis, 0.25, "S", periods=2, settle_periods=1)) / IN_PER_LBF
    paper = _printed(axis, 0)
    return ClaimRow(f"S within its band, {AXES[axis]}, against the printed label ({p.sh_reading})",
                    f"{paper} in/lbf", f"{s:.3f} in/lbf at 0.25 Hz (rotating mass)",
                    "3 %: S is set by kp = J^2/S; the simulator realises it within 1-2 % at 0.25 Hz",
                    abs(s / paper - 1) < 0.03, DESIGN_INPUT, "Sec. VI-A, Fig. 14")


def claim_s_plus_h(p: RccParams = DEFAULT_PARAMS, axis: int = 1) -> ClaimRow:
    h = (p.paper_tangential_compensator, p.paper_normal_compensator)
    a = abs(measure_response(p, axis, 0.5, "S", h=h, periods=3, settle_periods=1)) / IN_PER_LBF
    paper = _printed(axis, 2)
    return ClaimRow(f"S + H within the band, {AXES[axis]}, against the printed label ({p.sh_reading})",
                    f"{paper} in/lbf", f"{a:.3f} in/lbf at 0.5 Hz (rotating mass, the paper's H)",
                    "3 %: S and H are both set by the design; the simulator realises S + H within 3 % at 0.5 Hz",
                    abs(a / paper - 1) < 0.03, DESIGN_INPUT, "Sec. VI-B1, Fig. 15")


def claim_edge_force(p: RccParams = DEFAULT_PARAMS, axis: int = 1) -> ClaimRow:
    out = edge_run(p, axis)
    paper = 2.0 if axis == 1 else 0.16
    fig = 16 if axis == 1 else 17
    h = np.array(out["h"]) / IN_PER_LBF
    if out["diverged"]:
        sim = "diverged"
    else:
        sim = f"{out['final'] / LBF:.3f} lbf, ripple {out['ripple'] / LBF:.3f} lbf p-p"
    ok = (not out["diverged"]) and abs(out["final"] / LBF / paper - 1) < 0.10 and out["ripple"] / LBF < 0.1 * paper
    return ClaimRow(f"Fig. {fig}: settled force along {'Xn' if axis else 'Xt'}, end effector moved 0.5 in beyond "
                    f"the edge (E = {STIFF_WALL:.0e} N/m; H = 1/K - S = ({h[0]:.3f}, {h[1]:.3f}) in/lbf (t, n))",
                    f"{paper} lbf", sim, "10 % on the mean, ripple < 10 %: read off the figure; includes 1/E "
                    "(0.7 %) and the 0.5 in large-deflection kinematics", bool(ok), REPRODUCED,
                    "Sec. VI-B2, eqs. (6), (10)")


def claim_fig16_normal_loop(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    """Fig. 16's normal design alone: as :func:`claim_edge_force` on Xn, but with the tangential H of
    Section VI-B1 instead of the Figs. 16-17 one (which fails on its own, row fig17_force)."""
    out = edge_run(p, 1, other_h=p.paper_tangential_compensator)
    ok = (not out["diverged"]) and abs(out["final"] / LBF / 2.0 - 1) < 0.10 and out["ripple"] / LBF < 0.2
    sim = "diverged" if out["diverged"] else (f"{out['final'] / LBF:.3f} lbf, ripple {out['ripple'] / LBF:.3f} lbf "
                                              f"p-p, Xt force max {out['other_max'] / LBF:.4f} lbf")
    return ClaimRow("Fig. 16 variant: force along Xn after the 0.5 in move with H_n = 1/Kn - S_n and the "
                    f"tangential H of Sec. VI-B1 ({p.paper_tangential_compensator / IN_PER_LBF:.3g} in/lbf)",
                    "2.0 lbf", sim, "10 % on the mean, ripple < 10 % (as fig16_force)", bool(ok), REPRODUCED,
                    "Sec. VI-B2, eqs. (6), (10)")


def claim_edge_other_axis(p: RccParams = DEFAULT_PARAMS, axis: int = 1) -> ClaimRow:
    out = edge_run(p, axis)
    q = p.force_resolution / LBF
    sim = "diverged" if out["diverged"] else f"max {out['other_max'] / LBF:.4f} lbf"
    return ClaimRow(f"Fig. {16 if axis == 1 else 17}: force along {'Xt' if axis else 'Xn'} during the 0.5 in move",
                    "remains at zero", sim, f"one sensor count ({q:.1e} lbf)",
                    (not out["diverged"]) and out["other_max"] / LBF <= q * (1 + 1e-9), REPRODUCED, "Sec. VI-B2")


def claim_fig18(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    sim = S.RccSim(p)
    dev = 0.0
    for k in range(600):
        sim.tick(2e-3 if 100 <= k < 400 else 0.0, 0.0, p.paper_tangential_compensator, p.paper_normal_compensator)
        dev = max(dev, abs(math.degrees(sim.data.qpos[2])))
    count = math.degrees(p.resolver_step)
    ok = (not sim.diverged) and dev < count
    return ClaimRow("Fig. 18: theta4 during a 2 mm step of the Xt command (theta1 ~5 deg)", "stays at 180 deg",
                    f"max deviation {dev:.4f} deg", f"one resolver count ({count:.3f} deg), the smallest "
                    "the hardware sees", ok, REPRODUCED, "Sec. VI-B3")


def _bound_ratios(p: RccParams, axis: int, bound: Callable) -> list[float]:
    g = C.design_gains(p)
    return [bound(g, axis, E) / C.bound_sampled(g, axis, E) for E in SWEEP_E]


def claim_eq13_sufficient(p: RccParams = DEFAULT_PARAMS, axis: int = 1) -> ClaimRow:
    r = _bound_ratios(p, axis, C.bound_eq13)
    return ClaimRow(f"(13) guarantees stability (below the exact sampled-loop boundary), {AXES[axis]}",
                    "stability criterion", f"(13)/exact = {min(r):.2f}..{max(r):.2f} over E = 1e3..3e5 N/m",
                    "(13)/exact < 1 at every E (a sufficient condition may not exceed the boundary)",
                    max(r) < 1.0, REPRODUCED, "Sec. V (8), Sec. VI-B1 (13)")


def claim_eq14_sufficient(p: RccParams = DEFAULT_PARAMS, axis: int = 1) -> ClaimRow:
    r = _bound_ratios(p, axis, C.bound_eq14)
    worst = int(np.argmax(r))
    over = [E for E, x in zip(SWEEP_E, r, strict=False) if x >= 1.0]
    where = f"; > 1 from E = {over[0]:.2g} N/m" if over else ""
    return ClaimRow(f"(14) guarantees stability (below the exact sampled-loop boundary), {AXES[axis]}",
                    "H must satisfy (14) (G ~ 1 in band)", f"(14)/exact = {min(r):.2f}..{max(r):.2f}; worst at "
                    f"E = {SWEEP_E[worst]:.0e} N/m{where}", "(14)/exact < 1 at every E (the paper uses (14) as the "
                    "design condition)", max(r) < 1.0, REPRODUCED, "Sec. VI-B1 (14)")


def claim_paper_h_stiff_wall(p: RccParams = DEFAULT_PARAMS, axis: int = 1) -> ClaimRow:
    h = (p.paper_tangential_compensator, p.paper_normal_compensator)[axis]
    ok = contact_is_stable(p, STIFF_WALL, h, axis)
    exact = C.bound_sampled(C.design_gains(p), axis, STIFF_WALL)
    return ClaimRow(f"the paper's H = {h / IN_PER_LBF:.3g} in/lbf stable against a stiff wall, {AXES[axis]}",
                    "stable (chosen for a rigid environment)", f"{'stable' if ok else 'unstable'} in simulation "
                    f"(exact bound {exact / IN_PER_LBF:.3f} in/lbf at E = {STIFF_WALL:.0e} N/m)",
                    "stable or not (simulated contact, 0.6 s)", ok, REPRODUCED, "Sec. VI-B1")


def claim_eq14_vs_simulated(p: RccParams = DEFAULT_PARAMS, axis: int = 1) -> ClaimRow:
    """(14) against the boundary found by simulating contact (MuJoCo), not the eigenvalue model."""
    g = C.design_gains(p)
    Es = SWEEP_E[::2]
    sim_b = [stability_boundary(p, E, axis, h_hi=0.1, iterations=9) for E in Es]
    r14 = [C.bound_eq14(g, axis, E) / b for E, b in zip(Es, sim_b, strict=False)]
    r13 = [C.bound_eq13(g, axis, E) / b for E, b in zip(Es, sim_b, strict=False)]
    return ClaimRow(f"(14) guarantees stability against the simulated (MuJoCo) boundary, {AXES[axis]}",
                    "H must satisfy (14)", f"(14)/simulated = {min(r14):.2f}..{max(r14):.2f}; (13)/simulated = "
                    f"{min(r13):.2f}..{max(r13):.2f}", "(14)/simulated < 1 at every E (the simulated boundary "
                    "is found to 1/9 of a bisection octave)", max(r14) < 1.0, REPRODUCED, "Sec. VI-B1 (13), (14)")


def claim_deburr_pass(p: RccParams = DEFAULT_PARAMS) -> ClaimRow:
    """One deburring pass of ``RccDeburr-v0`` (its own device, ``params.ENV_PARAMS``; ``p`` is not
    used) with the paper's fixed H. The paper prints no deburring numbers, so the row is a design
    input: it shows only that the pass runs to the end without diverging."""
    from impedance_envs.baselines.rcc import RccFixedHBaseline
    from impedance_envs.rcc.envs import RccDeburrEnv
    env = RccDeburrEnv()
    obs, _ = env.reset(seed=0, options={"part_seed": 1})
    pol = RccFixedHBaseline(env)
    term = trunc = False
    info: dict = {}
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol.predict(obs)[0])
    diverged = bool(env.sim.diverged)
    m = info.get("metrics", {})
    shown = ", ".join(f"{k} {v:.3g}" for k, v in m.items() if isinstance(v, (int, float)))
    return ClaimRow("RccDeburr-v0 pass with the paper's fixed H (part_seed 1, the env's device)",
                    "(no numbers in the paper)",
                    ("diverged; " if diverged else "") + shown, "runs to the end without diverging",
                    not diverged and bool(trunc or term), DESIGN_INPUT, "Sec. III, Fig. 5")


#: Why each known non-reproduction fails (``Claim.xfail``), under the default reading ``printed_axes``.
_TANGENTIAL_H16 = "same tangential instability (H_t = 2.93 in/lbf)"
_EQ14_SIMULATED = "(14) exceeds the simulated boundary against stiff walls"


def _per_axis(name: str, fn, slow: bool = False, xfail: tuple[str | None, str | None] = (None, None)) -> list[Claim]:
    """The claims ``name_t`` (axis 0) and ``name_n`` (axis 1) of one function; ``xfail`` per axis (t, n)."""
    return [Claim(f"{name}_{'tn'[a]}", fn, {"axis": a}, slow=slow, xfail=xfail[a]) for a in (0, 1)]


CLAIMS: tuple[Claim, ...] = (
    Claim("l5_eq4", claim_l5), Claim("l0", claim_l0), Claim("j0_m0_diagonal", claim_j0_m0),
    Claim("theta4_5deg", claim_theta4_5deg), Claim("resolution", claim_resolution),
    Claim("straight_line_eq3", claim_straight_line), Claim("manipulability_fig9", claim_manipulability),
    *_per_axis("g_bandwidth", claim_g_bandwidth, xfail=(
        "printed_axes: S_t = 0.197 in/lbf gives the stiffer tangential loop, 25.8 Hz with "
        "critical damping (the normal axis, 15.6 Hz, matches)", None)),
    *_per_axis("s_in_band", claim_s_in_band),
    *_per_axis("s_plus_h", claim_s_plus_h, xfail=(
        "printed_axes reads the S + H sentence as transposed: tangential S + H = 0.391, printed 0.7",
        "printed_axes reads the S + H sentence as transposed: normal S + H = 0.71, printed 0.39")),
    Claim("fig16_force", claim_edge_force, {"axis": 1},
          xfail="the Figs. 16-17 controller's H_t = 1/0.32 - 0.197 = 2.93 in/lbf exceeds the ~1.1 in/lbf "
                "at which the H loop through the tool's inertial force in the sensor goes unstable: the "
                "tangential axis oscillates and drags the normal force"),
    Claim("fig16_other_axis", claim_edge_other_axis, {"axis": 1}, xfail=_TANGENTIAL_H16),
    Claim("fig16_normal_loop", claim_fig16_normal_loop),
    Claim("fig17_force", claim_edge_force, {"axis": 0}, xfail=_TANGENTIAL_H16),
    Claim("fig17_other_axis", claim_edge_other_axis, {"axis": 0}, xfail=_TANGENTIAL_H16),
    Claim("fig18_uncoupled", claim_fig18),
    *_per_axis("eq13_sufficient", claim_eq13_sufficient),
    *_per_axis("eq14_sufficient", claim_eq14_sufficient, xfail=(
        "(14) (G ~ 1) exceeds the exact sampled-loop boundary against walls >= 1e5 N/m (up to 2.2x at 3e5 N/m)",
        "(14) exceeds the exact sampled-loop boundary against walls >= 1e5 N/m (up to 1.9x at 3e5 N/m)")),
    *_per_axis("paper_h_stiff_wall", claim_paper_h_stiff_wall, xfail=(
        "H_t = 0.194 in/lbf lies above the exact bound 0.163 in/lbf against 1e5 N/m "
        "(1 ms sampling, 100 Hz force filter, tool inertia in the sensor)", None)),
    *_per_axis("eq14_vs_simulated", claim_eq14_vs_simulated, slow=True, xfail=(_EQ14_SIMULATED, _EQ14_SIMULATED)),
    Claim("deburr_pass", claim_deburr_pass),
)
CLAIMS_BY_ID = claims_by_id(CLAIMS)


# ---------------------------------------------------------------------------------------------
# Which reading of Section VI keeps more printed numbers
# ---------------------------------------------------------------------------------------------

def sh_reading_scorecard(reading: str) -> dict[str, bool]:
    """For one reading of Section VI (``params.py``), whether each of ten printed numbers holds on
    the simulated device: S_n, S_t (Fig. 14 rotating-mass measurement against the printed label),
    H_n, H_t (the reading's H against the printed label), (S + H)_n, (S + H)_t (Fig. 15 measurement),
    the 15 Hz G bandwidth per axis (simulated, critically damped joint loops, :data:`BANDWIDTH_TOL`)
    and Kn = 4.0, Kt = 0.32 lbf/in (Figs. 16-17: the constant H = 1/K - S keeps the sampled contact
    loop stable against :data:`STIFF_WALL`)."""
    p = RccParams(sh_reading=reading)
    g = C.design_gains(p)
    out = {}
    for axis, a in ((1, "n"), (0, "t")):
        out[f"S_{a}"] = claim_s_in_band(p, axis).verdict
        h = (p.paper_tangential_compensator, p.paper_normal_compensator)[axis] / IN_PER_LBF
        out[f"H_{a}"] = bool(abs(h - _printed(axis, 1)) < 1e-9)
        out[f"(S+H)_{a}"] = claim_s_plus_h(p, axis).verdict
        out[f"15 Hz G bandwidth, {a}"] = claim_g_bandwidth(p, axis).verdict
        h16 = figs16_17_compensator(p, axis)
        out[f"K{a} (Fig. {16 if axis else 17})"] = bool(C.sampled_loop_radius(g, axis, STIFF_WALL, h16) < 1.0)
    return out
