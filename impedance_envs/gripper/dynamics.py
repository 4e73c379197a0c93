"""The state equation of Brown's gripper (1985, Appendix B) and its compiled fixed-step integrator.

This module is the one source of the gripper's physics. :func:`derivative` is the listing of Appendix B
with its typos fixed (``if = ...`` -> ``f = ...``, ``fs`` -> ``f2``, ``1.2e - 4`` -> ``1.2e-4``). Everything
else (simulate, the envs, the batched envs, the LSODA reference, the linearisation) calls these functions.

Armature current (App. B, "compute left motor current and voltage"). The listing sets the current to the
clipped driver output, ``Ia = clip(y[16], +-Imax)``, whenever the voltage this needs,
``V = Ra*Ia + La*(Ia - Ia_sv)/dt + Ka*w``, is within +-Vmax; otherwise it clamps V at +-Vmax and solves the
armature circuit for the current by implicit Euler, ``Ia = (V + La*Ia_sv/dt - Ka*w)/(Ra + La/dt)``. Its
``Ia_sv/dt`` makes the listing depend on the integration step; the model here is the listing's dt -> 0 limit,
written as an ODE with one switching state per motor (``current_model="listing"``, the default):

* Ic = clip(y[16], +-Imax) is the commanded current and dIc/dt = dy[16] where not clipped, else 0.
* State 18 (19) is the slew deficit e = Ia - Ic. In tracking mode, e == 0 exactly, the current follows the
  command at the rate dIa/dt = clip(dIc/dt, lo, hi), lo/hi = (-+Vmax - Ra*Ia - Ka*w)/La the rates the voltage
  limit allows, so de/dt = 0 unless the limit binds (RK4 stage values keep e == 0.0 bit for bit).
* In slew mode, e != 0, the driver sits at V = Vmax*sign(Ic - Ia) and dIa/dt = (V - Ra*Ia - Ka*w)/La.
* When e changes sign or reaches 0 within an accepted step (at any RK4 stage), the integrator sets e = 0:
  the current has caught up with the command (:func:`_rk4_step`).

The driver voltage readout is V = Ra*Ia + Ka*w + La*dIa/dt (App. B V1, V2). In tracking mode the armature
current is not a state with a pole of its own: the current loop of a real driver is taken as infinitely fast,
as in the listing. ``current_model="first_order"`` keeps, for studies, a first-order current loop instead:
V = clip(Ra*Ic + Ka*w + La*(Ic - Ia)/tau_i, +-Vmax), tau_i = ``current_loop_tau`` (a pole near -1/tau_i).
Read the current with :func:`armature_currents` (or the readout ``O_IA1``/``O_IA2``), never from state 18.

State vector (20), global x: left finger opens toward -x, right toward +x, both 0 when closed::

    0 x1   left finger position [m]          10 left velocity RC network   [m]
    1 v1   left finger velocity [m/s]        11 left acceleration RC       [m/s]
    2 th1  left motor angle [rad]            12 right velocity RC          [m]
    3 w1   left motor angular vel. [rad/s]   13 right acceleration RC      [m/s]
    4 x2   right finger position             14 common-mode velocity RC    [m]
    5 v2   right finger velocity             15 common-mode acceleration RC [m/s]
    6 th2  right motor angle                 16 left motor-driver pole (current command) [A]
    7 w2   right motor angular velocity      17 right motor-driver pole [A]
    8 xb   ball position                     18 left slew deficit Ia1 - clip(x16) [A]
    9 vb   ball velocity                     19 right slew deficit Ia2 - clip(x17) [A]

Inputs per step: position commands u1, u2 and the position-sensor noise n1, n2 (the controller sees
x + n). Gains g = (a, b, c, d, e, f). Parameters are packed into a float64 vector by :func:`pack_params`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from impedance_envs.gripper.layout import S
from impedance_envs.gripper.params import Ball, GripperParams

N_STATE = len(S)
#: values of GripperParams.current_model, as packed into P_CURMODEL
CURRENT_MODELS = {"first_order": 0.0, "listing": 1.0}

# --- layout of the packed parameter vector ---
(P_M, P_P, P_RG, P_H, P_KG, P_PG, P_RA, P_LA, P_KA, P_KM, P_JM, P_BM, P_RC, P_TD, P_TI, P_VMAX, P_IMAX,
 P_FS, P_VS, P_DET, P_DETP, P_STOPS, P_KSTOP, P_PSTOP, P_XL0, P_XL1, P_XR0, P_XR1, P_DITH_A, P_DITH_W,
 P_BALL, P_R, P_M3, P_K3, P_P3,
 # reciprocals, so that the kernel multiplies instead of dividing
 P_INV_RC, P_INV_TD, P_INV_LA, P_INV_JM, P_INV_M, P_INV_M3, P_LA_OVER_TI, P_M_OVER_TAU,
 # arm (gripper body) acceleration alpha*sin(w t), an environment input (GripperParams.arm_*)
 P_ARM_A, P_ARM_W,
 # current model (CURRENT_MODELS); forced slew direction of each motor (0 = from sign(e); +-1 only used by
 # the event-located reference, reference.py, which holds the mode over a segment)
 P_CURMODEL, P_SLEWDIR1, P_SLEWDIR2,
 # 1.0: locate the on/off events of the ball contacts and gear faces in the step (GripperParams.contact_events)
 P_CONTACT_EV, N_PARAMS) = range(50)

# --- layout of the per-sample readout vector (see :func:`readout`) ---
# O_IA*: armature currents; O_VREQ*: the voltage Ra*Ic + Ka*w + La*dIc/dt that tracking the command needs
(O_FL, O_FR, O_V1, O_V2, O_GEAR1, O_GEAR2, O_ACC1, O_ACC2, O_VEST1, O_AEST1, O_VEST2, O_AEST2, O_CMD1, O_CMD2,
 O_IA1, O_IA2, O_VREQ1, O_VREQ2, N_OUT) = range(19)

# --- layout of the integrator's bookkeeping vector ``aux`` (kept across calls, e.g. by an env) ---
# 0,1: held current commands (zero-order hold); 2: steps until the next control sample;
# 3,4: last gear face in contact (+1/-1, 0 = none yet); 5,6: gear-face switch counts;
# 7,8: peak contact force (left, right) since the counters were zeroed; 9: diverged flag; 10: time [s];
# 11-14: first impact (Sec. IV's measure, at step resolution): state (0 none yet, 1 in it, 2 over), side
# (0 left, 1 right), time of touch-down [s], peak force [N]; see metrics.first_impact for the definition
(A_HOLD1, A_HOLD2, A_NEXT, A_FACE1, A_FACE2, A_SW1, A_SW2, A_PK1, A_PK2, A_DIV, A_TIME, A_FI_STATE, A_FI_SIDE,
 A_FI_TIME, A_FI_PEAK, N_AUX) = range(16)

#: |state| beyond this (any component) counts as divergence; positions are centimetres, angles a few rad.
DIVERGENCE_LIMIT = 1e6


def steps_per_period(period: float, step: float, period_name: str = "period",
                     step_name: str = "physics_step") -> int:
    """Fixed integration steps per ``period`` (an agent period, a supervisor period, a control sample): the
    one place the ratio is taken. Refuses a period that is not an integer multiple of the step (relative
    tolerance 1e-9), naming both arguments."""
    for name, v in ((period_name, period), (step_name, step)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
    ratio = period / step
    if not math.isfinite(ratio):
        raise ValueError(f"{step_name} = {step!r} s is too small for {period_name} = {period!r} s")
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise ValueError(f"{period_name} = {period!r} s is not an integer multiple of the step "
                         f"({step_name} = {step!r} s)")
    return n


def hold_steps_for(params: GripperParams, step: float) -> int:
    """Control sample period of ``params.control_sample_rate`` in integration steps (0 = analog control)."""
    rate = params.control_sample_rate
    if rate <= 0:
        return 0
    return steps_per_period(1.0 / rate, step, "1/GripperParams.control_sample_rate", "step")


def noise_hold_steps(params: GripperParams, step: float) -> int:
    """Integration steps each position-sensor noise sample is held (``params.sensor_noise_hold``), >= 1."""
    return max(1, int(round(params.sensor_noise_hold / step)))


def pack_params(params: GripperParams, ball: Ball | None) -> np.ndarray:
    """Pack the dataclasses into the float64 vector :func:`derivative` reads."""
    p = np.zeros(N_PARAMS)
    p[P_M] = params.finger_mass
    p[P_P] = params.finger_damping
    p[P_RG] = params.pinion_radius
    p[P_H] = params.backlash
    p[P_KG] = params.gear_stiffness
    p[P_PG] = params.gear_damping
    p[P_RA] = params.armature_resistance
    p[P_LA] = params.armature_inductance
    p[P_KA] = params.emf_constant
    p[P_KM] = params.torque_constant
    p[P_JM] = params.armature_inertia
    p[P_BM] = params.armature_damping
    p[P_RC] = params.differentiator_tau
    p[P_TD] = params.driver_tau
    p[P_TI] = params.current_loop_tau
    p[P_VMAX] = params.voltage_limit
    p[P_IMAX] = params.current_limit
    p[P_FS] = params.static_friction
    p[P_VS] = params.friction_velocity
    p[P_DET] = params.detent_force
    p[P_DETP] = params.detent_period
    p[P_STOPS] = 1.0 if params.travel_limits else 0.0
    p[P_KSTOP] = params.stop_stiffness
    p[P_PSTOP] = params.stop_damping
    (p[P_XL0], p[P_XL1]), (p[P_XR0], p[P_XR1]) = params.finger_limits
    p[P_DITH_A] = params.dither_amplitude
    p[P_DITH_W] = 2.0 * math.pi * params.dither_frequency
    p[P_INV_RC] = 1.0 / params.differentiator_tau
    p[P_INV_TD] = 1.0 / params.driver_tau
    p[P_INV_LA] = 1.0 / params.armature_inductance
    p[P_INV_JM] = 1.0 / params.armature_inertia
    p[P_INV_M] = 1.0 / params.finger_mass
    p[P_LA_OVER_TI] = params.armature_inductance / params.current_loop_tau
    p[P_M_OVER_TAU] = params.finger_mass / params.friction_stick_tau
    p[P_ARM_A] = params.arm_acceleration
    p[P_ARM_W] = 2.0 * math.pi * params.arm_frequency
    p[P_CURMODEL] = CURRENT_MODELS[params.current_model]
    p[P_CONTACT_EV] = 1.0 if params.contact_events else 0.0
    set_ball(p, ball)
    return p


def set_ball(p: np.ndarray, ball: Ball | None) -> None:
    """Overwrite the ball entries of a packed vector in place (envs resample the object per episode)."""
    if ball is None:
        p[P_BALL], p[P_R], p[P_M3], p[P_K3], p[P_P3] = 0.0, 0.0, 1.0, 0.0, 0.0
    else:
        p[P_BALL], p[P_R], p[P_M3], p[P_K3], p[P_P3] = 1.0, ball.radius, ball.mass, ball.stiffness, ball.damping
    p[P_INV_M3] = 1.0 / p[P_M3] if p[P_BALL] > 0.0 else 0.0


def initial_state(params: GripperParams, ball: Ball | None,
                  left: float = -0.03175, right: float = 0.03175) -> np.ndarray:
    """Fingers at rest at ``left``/``right`` (default fully open), each motor angle x/rg (gear centred in its
    backlash), differentiators at their steady state for those positions, currents zero (tracking), ball at
    rest."""
    x = np.zeros(N_STATE)
    x[S.X1], x[S.X2] = left, right
    x[S.TH1], x[S.TH2] = left / params.pinion_radius, right / params.pinion_radius
    x[S.XB] = ball.position if ball is not None else 0.0
    x[S.RC_V1], x[S.RC_V2], x[S.RC_VC] = left, right, left + right
    return x


@nb.njit(cache=True, inline="always", error_model="numpy")
def _gear_force(slip: float, slip_rate: float, H: float, kg: float, pg: float) -> float:
    """App. B: the gear pushes only while its teeth touch (|rg*theta - x| > H), and only toward contact."""
    if slip > H:
        f = (slip - H) * kg + slip_rate * pg
        return f if f > 0.0 else 0.0
    if slip < -H:
        f = (slip + H) * kg + slip_rate * pg
        return f if f < 0.0 else 0.0
    return 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def _contact_forces(x1, v1, x2, v2, xb, vb, has_ball, R, k3, p3):
    """App. B "rubber ball force": one-sided spring-dampers between each finger and the ball, never pulling.
    Left (f2) while x1 - xb + R > 0, right (f3) while xb + R - x2 > 0."""
    f2 = 0.0
    f3 = 0.0
    if has_ball > 0.0:
        pen = x1 - xb + R
        if pen > 0.0:
            f2 = pen * k3 + (v1 - vb) * p3
            f2 = f2 if f2 > 0.0 else 0.0
        pen = xb + R - x2
        if pen > 0.0:
            f3 = pen * k3 + (vb - v2) * p3
            f3 = f3 if f3 > 0.0 else 0.0
    return f2, f3


@nb.njit(cache=True, inline="always", error_model="numpy")
def _contacts(x, p):
    """:func:`_contact_forces` (left, right) at state ``x`` with packed params ``p``."""
    return _contact_forces(x[S.X1], x[S.V1], x[S.X2], x[S.V2], x[S.XB], x[S.VB], p[P_BALL], p[P_R], p[P_K3],
                           p[P_P3])


@nb.njit(cache=True, inline="always", error_model="numpy")
def _current_commands(x1, x2, r10, r11, r12, r13, r14, r15, u1, u2, n1, n2, irc, a, b, c, d, e, f):
    """App. B dy[16], dy[17]: the Fig. 2 feedback on the measured positions x + n and the RC estimates.

    Returns (cmd1, cmd2, vel1, acc1, vel2, acc2): velocity estimate dy[10] = (y - y10)/RC and acceleration
    estimate dy[11] = (dy[10] - y11)/RC of each finger and of the common mode (x1 + x2)."""
    y1 = x1 + n1
    y2 = x2 + n2
    vel1 = (y1 - r10) * irc
    acc1 = (vel1 - r11) * irc
    vel2 = (y2 - r12) * irc
    acc2 = (vel2 - r13) * irc
    velc = (y1 + y2 - r14) * irc
    accc = (velc - r15) * irc
    cm = -d * accc - e * velc
    cmd1 = -a * acc1 - b * vel1 + (c + f) * (u1 - y1) + cm + f * (u2 - y2)
    cmd2 = -a * acc2 - b * vel2 + (c + f) * (u2 - y2) + cm + f * (u1 - y1)
    return cmd1, cmd2, vel1, acc1, vel2, acc2, velc, accc


@nb.njit(cache=True, inline="always", error_model="numpy")
def _feedback(x, u1, u2, n1, n2, g, p):
    """:func:`_current_commands` at state ``x`` with gains ``g`` = (a, b, c, d, e, f) and packed params ``p``."""
    return _current_commands(x[S.X1], x[S.X2], x[S.RC_V1], x[S.RC_A1], x[S.RC_V2], x[S.RC_A2], x[S.RC_VC],
                             x[S.RC_AC], u1, u2, n1, n2, p[P_INV_RC], g[0], g[1], g[2], g[3], g[4], g[5])


@nb.njit(cache=True, inline="always", error_model="numpy")
def _commanded_current(x16, dx16, imax):
    """App. B ``Ia1 = y[16]`` clipped to +-Imax, and its rate (0 while the clip holds)."""
    if x16 >= imax:
        return imax, 0.0
    if x16 <= -imax:
        return -imax, 0.0
    return x16, dx16


@nb.njit(cache=True, inline="always", error_model="numpy")
def _armature(x16, dx16, e, w, slewdir, model, imax, vmax, ra, ka, la, ila, la_over_ti):
    """One motor's armature circuit (App. B "compute left motor current and voltage"; module docstring).

    Returns (Ia, dIa/dt, de/dt, V, V_required): the armature current, its rate, the rate of the slew deficit
    e = Ia - Ic, the driver voltage and the voltage that tracking the command needs."""
    ic, dic = _commanded_current(x16, dx16, imax)
    ia = ic + e
    back = ra * ia + ka * w
    vreq = ra * ic + ka * w + la * dic
    if model > 0.0:
        if e == 0.0 and slewdir == 0.0:
            # tracking: the current follows the command at the rates the voltage limit allows
            lo = (-vmax - back) * ila
            hi = (vmax - back) * ila
            dia = dic if dic < hi else hi
            dia = dia if dia > lo else lo
        else:
            # slew: the driver at its limit, toward the command
            if slewdir != 0.0:
                v = vmax * slewdir
            else:
                v = vmax if e < 0.0 else -vmax
            dia = (v - back) * ila
        v = back + la * dia
    else:
        # first-order current loop of time constant tau_i (study option)
        v = ra * ic + ka * w - la_over_ti * e
        v = v if v < vmax else vmax
        v = v if v > -vmax else -vmax
        dia = (v - back) * ila
    v = v if v < vmax else vmax
    v = v if v > -vmax else -vmax
    return ia, dia, dia - dic, v, vreq


@nb.njit(cache=True, inline="always", error_model="numpy")
def armature_currents(x, imax):
    """(Ia1, Ia2) [A] at state ``x``: the clipped command plus the slew deficit (states 16-19)."""
    i1 = x[S.CMD1] if x[S.CMD1] < imax else imax
    i1 = i1 if i1 > -imax else -imax
    i2 = x[S.CMD2] if x[S.CMD2] < imax else imax
    i2 = i2 if i2 > -imax else -imax
    return i1 + x[S.SLEW1], i2 + x[S.SLEW2]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _finger_extras(xf, vf, f_other, lo, hi, fs, vs, mass_over_tau, stops, kstop, pstop):
    """Section V hardware effects on one slide: static friction and the travel end stops.

    Friction (Sec. V: "the frictional force appears to be a constant independent of velocity"): a Karnopp-type
    stick-slip law. Outside the stick band |v| < vs it is Coulomb, -fs*sign(v). Inside, it holds the slide:
    it cancels the other forces ``f_other`` and brakes the residual velocity with time constant tau, up to
    +-fs; larger forces break it free (this is what dither exploits). Helpers take scalars only: array
    arguments would cost numba a reference-count pair per call."""
    f = 0.0
    if stops > 0.0:
        if xf < lo:
            s = kstop * (lo - xf) - pstop * vf
            f += s if s > 0.0 else 0.0
        elif xf > hi:
            s = kstop * (hi - xf) - pstop * vf
            f += s if s < 0.0 else 0.0
    if fs > 0.0:
        if abs(vf) >= vs:
            f -= fs if vf > 0.0 else -fs
        else:
            hold = -(f_other + f) - mass_over_tau * vf
            f += hold if abs(hold) <= fs else (fs if hold > 0.0 else -fs)
    return f


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def derivative(t, x, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, dx):
    """dx/dt of the 20-state gripper model (Brown 1985, App. B), written into ``dx``.

    ``use_hold`` > 0 replaces the analog current commands by the held values (digital control, Sec. IV).
    Returns nothing; see :func:`readout` for forces, voltages and estimates at a state.
    """
    P, rg, H, kg, pg = p[P_P], p[P_RG], p[P_H], p[P_KG], p[P_PG]
    # gear forces, left and right (App. B "gear force")
    f1l = _gear_force(rg * x[S.TH1] - x[S.X1], rg * x[S.W1] - x[S.V1], H, kg, pg)
    f1r = _gear_force(rg * x[S.TH2] - x[S.X2], rg * x[S.W2] - x[S.V2], H, kg, pg)
    # ball contacts, one-sided (App. B "rubber ball force"; f2 left, f3 right)
    f2, f3 = _contacts(x, p)
    # fingers (App. B dy[1], dy[5]) with the optional Sec. V slide effects
    dx[S.X1] = x[S.V1]
    iM = p[P_INV_M]
    fs, vs, mt, stops, kstop, pstop = p[P_FS], p[P_VS], p[P_M_OVER_TAU], p[P_STOPS], p[P_KSTOP], p[P_PSTOP]
    fo = -P * x[S.V1] + f1l - f2
    dx[S.V1] = (fo + _finger_extras(x[S.X1], x[S.V1], fo, p[P_XL0], p[P_XL1], fs, vs, mt, stops, kstop, pstop)) * iM
    dx[S.X2] = x[S.V2]
    fo = -P * x[S.V2] + f1r + f3
    dx[S.V2] = (fo + _finger_extras(x[S.X2], x[S.V2], fo, p[P_XR0], p[P_XR1], fs, vs, mt, stops, kstop, pstop)) * iM
    # electronics (App. B dy[10]..dy[17])
    cmd1, cmd2, vel1, acc1, vel2, acc2, velc, accc = _feedback(x, u1, u2, n1, n2, g, p)
    if use_hold > 0:
        cmd1 = hold1
        cmd2 = hold2
    if p[P_DITH_A] > 0.0:
        dith = p[P_DITH_A] * math.sin(p[P_DITH_W] * t)
        cmd1 += dith
        cmd2 += dith
    dx[S.RC_V1] = vel1
    dx[S.RC_A1] = acc1
    dx[S.RC_V2] = vel2
    dx[S.RC_A2] = acc2
    dx[S.RC_VC] = velc
    dx[S.RC_AC] = accc
    itd = p[P_INV_TD]
    dx[S.CMD1] = (cmd1 - x[S.CMD1]) * itd
    dx[S.CMD2] = (cmd2 - x[S.CMD2]) * itd
    # motors: armature current (App. B "compute left motor current and voltage"), torque Km*Ia (dy[3], dy[7])
    iLa, Ra, Ka, Km, iJm, bm = p[P_INV_LA], p[P_RA], p[P_KA], p[P_KM], p[P_INV_JM], p[P_BM]
    imax, vmax, lti, La, model = p[P_IMAX], p[P_VMAX], p[P_LA_OVER_TI], p[P_LA], p[P_CURMODEL]
    ia1, _, dx[S.SLEW1], _, _ = _armature(x[S.CMD1], dx[S.CMD1], x[S.SLEW1], x[S.W1], p[P_SLEWDIR1], model,
                                          imax, vmax, Ra, Ka, La, iLa, lti)
    ia2, _, dx[S.SLEW2], _, _ = _armature(x[S.CMD2], dx[S.CMD2], x[S.SLEW2], x[S.W2], p[P_SLEWDIR2], model,
                                          imax, vmax, Ra, Ka, La, iLa, lti)
    tq1 = 0.0
    tq2 = 0.0
    if p[P_DET] > 0.0:
        # detent wells every detent_period of finger travel: force -F*sin(2*pi*x/period) at the rack
        k = 2.0 * math.pi / p[P_DETP]
        tq1 = -p[P_DET] * math.sin(k * rg * x[S.TH1]) * rg
        tq2 = -p[P_DET] * math.sin(k * rg * x[S.TH2]) * rg
    dx[S.TH1] = x[S.W1]
    dx[S.W1] = (Km * ia1 - bm * x[S.W1] - f1l * rg + tq1) * iJm
    dx[S.TH2] = x[S.W2]
    dx[S.W2] = (Km * ia2 - bm * x[S.W2] - f1r * rg + tq2) * iJm
    # ball (App. B dy[8], dy[9])
    dx[S.XB] = x[S.VB]
    dx[S.VB] = (f2 - f3) * p[P_INV_M3]
    if p[P_ARM_A] != 0.0:
        # The coordinates move with the gripper body; an arm acceleration alpha(t) of the body is a pseudo-force
        # -m*alpha on every translating mass (fingers with slides, the held ball). The armatures only rotate
        # about axes fixed in the body and feel none.
        alpha = p[P_ARM_A] * math.sin(p[P_ARM_W] * t)
        dx[S.V1] -= alpha
        dx[S.V2] -= alpha
        if p[P_BALL] > 0.0:
            dx[S.VB] -= alpha


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def readout(t, x, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, dx, out):
    """Auxiliary outputs at state ``x`` (the paper's output equation): contact forces, driver voltages and
    armature currents, gear forces, true accelerations and the differentiator estimates. ``dx`` is scratch."""
    derivative(t, x, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, dx)
    rg, H, kg, pg = p[P_RG], p[P_H], p[P_KG], p[P_PG]
    out[O_GEAR1] = _gear_force(rg * x[S.TH1] - x[S.X1], rg * x[S.W1] - x[S.V1], H, kg, pg)
    out[O_GEAR2] = _gear_force(rg * x[S.TH2] - x[S.X2], rg * x[S.W2] - x[S.V2], H, kg, pg)
    out[O_FL], out[O_FR] = _contacts(x, p)
    model, imax, vmax, ra, ka, la, ila, lti = (p[P_CURMODEL], p[P_IMAX], p[P_VMAX], p[P_RA], p[P_KA], p[P_LA],
                                               p[P_INV_LA], p[P_LA_OVER_TI])
    out[O_IA1], _, _, out[O_V1], out[O_VREQ1] = _armature(x[S.CMD1], dx[S.CMD1], x[S.SLEW1], x[S.W1],
                                                          p[P_SLEWDIR1], model, imax, vmax, ra, ka, la, ila, lti)
    out[O_IA2], _, _, out[O_V2], out[O_VREQ2] = _armature(x[S.CMD2], dx[S.CMD2], x[S.SLEW2], x[S.W2],
                                                          p[P_SLEWDIR2], model, imax, vmax, ra, ka, la, ila, lti)
    out[O_ACC1] = dx[S.V1]
    out[O_ACC2] = dx[S.V2]
    cmd1, cmd2, vel1, acc1, vel2, acc2, velc, accc = _feedback(x, u1, u2, n1, n2, g, p)
    out[O_VEST1] = vel1
    out[O_AEST1] = acc1
    out[O_VEST2] = vel2
    out[O_AEST2] = acc2
    out[O_CMD1] = hold1 if use_hold > 0 else cmd1
    out[O_CMD2] = hold2 if use_hold > 0 else cmd2


@nb.njit(cache=True, inline="always", error_model="numpy")
def _switched(e0, e, c0, c, imax, model):
    """Device switch between a start (e0, c0) and a later value (e, c) of one motor's slew deficit and driver
    state: 1 the deficit (nonzero at the start) changed sign or reached 0 (catch-up; listing device only),
    2 the command crossed the +-Imax clip while the deficit is nonzero (dIc/dt jumps there, and with it de/dt;
    with the first-order loop, whose deficit is never held at 0, at every crossing), 0 neither."""
    clip = (abs(c0) - imax) * (abs(c) - imax) <= 0.0 and abs(c0) != imax
    if model <= 0.0:
        return 2 if clip else 0
    if e0 == 0.0:
        return 0
    if e0 * e <= 0.0:
        return 1
    return 2 if clip else 0


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _rk4_raw(t, x, h, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt):
    """One classical RK4 step, Brown (1985) App. A eqs. (31)-(35); x updated in place, k rows 0-3 the slopes.

    Returns the first device switch (:func:`_switched`) of the left and right motor seen at any stage or at
    the end. Loops run over the constant N_STATE so that LLVM unrolls and vectorises them."""
    k1 = k[0]
    k2 = k[1]
    k3 = k[2]
    k4 = k[3]
    hh = 0.5 * h
    e1 = x[S.SLEW1]
    e2 = x[S.SLEW2]
    c1 = x[S.CMD1]
    c2 = x[S.CMD2]
    imax = p[P_IMAX]
    model = p[P_CURMODEL]
    derivative(t, x, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k1)
    for i in range(N_STATE):
        xt[i] = x[i] + hh * k1[i]
    s1 = _switched(e1, xt[S.SLEW1], c1, xt[S.CMD1], imax, model)
    s2 = _switched(e2, xt[S.SLEW2], c2, xt[S.CMD2], imax, model)
    derivative(t + hh, xt, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k2)
    for i in range(N_STATE):
        xt[i] = x[i] + hh * k2[i]
    s1 = s1 if s1 > 0 else _switched(e1, xt[S.SLEW1], c1, xt[S.CMD1], imax, model)
    s2 = s2 if s2 > 0 else _switched(e2, xt[S.SLEW2], c2, xt[S.CMD2], imax, model)
    derivative(t + hh, xt, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k3)
    for i in range(N_STATE):
        xt[i] = x[i] + h * k3[i]
    s1 = s1 if s1 > 0 else _switched(e1, xt[S.SLEW1], c1, xt[S.CMD1], imax, model)
    s2 = s2 if s2 > 0 else _switched(e2, xt[S.SLEW2], c2, xt[S.CMD2], imax, model)
    derivative(t + h, xt, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k4)
    h6 = h / 6.0
    for i in range(N_STATE):
        x[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    s1 = s1 if s1 > 0 else _switched(e1, x[S.SLEW1], c1, x[S.CMD1], imax, model)
    s2 = s2 if s2 > 0 else _switched(e2, x[S.SLEW2], c2, x[S.CMD2], imax, model)
    return s1, s2


@nb.njit(cache=True, inline="always", error_model="numpy")
def _switch_time(kind, e0, de, c0, dc, imax, left):
    """Time to a device switch from the slopes at the start of a piece (linear estimate), capped at left."""
    s = left
    if kind == 1 and e0 * de < 0.0:
        s = -e0 / de
    elif kind == 2 and dc != 0.0:
        target = imax if (c0 > 0.0 or (c0 == 0.0 and dc > 0.0)) else -imax
        if abs(c0) > imax:
            target = imax if c0 > 0.0 else -imax
        s = (target - c0) / dc
    if not s > 0.0:
        s = 0.0
    return s if s < left else left


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _rk4_step(t, x, h, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt):
    """One RK4 step of size h (:func:`_rk4_raw`) with the switches of the listing's current device.

    k: (6, N_STATE) scratch (slopes, saved state). Two events make the slew deficit's rate jump: the
    catch-up (e reaches 0: the armature current caught up with its command and from then on tracks it,
    module docstring) and the command crossing its +-Imax clip while slewing (with the first-order loop, whose
    deficit is never held at 0: at every crossing). A step that contains one is
    split at its time, estimated from the rates at the start of the piece; at a catch-up e is set to 0. So
    no RK4 stage sees the other side of a switch (an O(h) error per switch otherwise). Returns True if the
    step was split."""
    x0 = k[4]
    imax = p[P_IMAX]
    tt = t
    left = h
    split = False
    for _ in range(6):
        for i in range(N_STATE):
            x0[i] = x[i]
        w1, w2 = _rk4_raw(tt, x, left, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt)
        if w1 == 0 and w2 == 0:
            return split
        t1 = _switch_time(w1, x0[S.SLEW1], k[0, S.SLEW1], x0[S.CMD1], k[0, S.CMD1], imax, left) if w1 > 0 else left
        t2 = _switch_time(w2, x0[S.SLEW2], k[0, S.SLEW2], x0[S.CMD2], k[0, S.CMD2], imax, left) if w2 > 0 else left
        s = t1 if t1 < t2 else t2
        if s >= left * (1.0 - 1e-9):
            # the switch falls at the end of the piece
            if w1 == 1:
                x[S.SLEW1] = 0.0
            if w2 == 1:
                x[S.SLEW2] = 0.0
            return split
        split = True
        for i in range(N_STATE):
            x[i] = x0[i]
        if s > 0.0:
            b1, b2 = _rk4_raw(tt, x, s, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt)
        else:
            b1 = 0
            b2 = 0
        # at the estimated catch-up the deficit left is O(s^2): project it if it crossed or is within 1e-9 of
        # where it started, else the next piece (a Newton step on the catch-up time) takes it the rest
        if b1 == 1 or (w1 == 1 and abs(x[S.SLEW1]) <= 1e-9 * abs(x0[S.SLEW1])):
            x[S.SLEW1] = 0.0
        if b2 == 1 or (w2 == 1 and abs(x[S.SLEW2]) <= 1e-9 * abs(x0[S.SLEW2])):
            x[S.SLEW2] = 0.0
        if s <= 0.0 and (w1 == 2 or w2 == 2):
            # a clip crossing right at the start of the piece: nothing to split, integrate the rest
            break
        tt += s
        left -= s
    # pieces exhausted, or a switch at the start of the piece: integrate the rest and project
    w1, w2 = _rk4_raw(tt, x, left, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt)
    if w1 == 1:
        x[S.SLEW1] = 0.0
    if w2 == 1:
        x[S.SLEW2] = 0.0
    return True


#: Most events located in one step, and most pieces taken to approach one (each takes a few; the rest of the step
#: is then integrated in one piece).
MAX_CONTACT_PIECES = 24
#: A piece that ends within this fraction of the step before a located contact event is closed by a piece of
#: about twice that length, which steps over the event (its straddle error is of the order of the force jump
#: times that length: negligible).
CONTACT_CROSS = 1e-9
#: A try past a contact event is retried this fraction of the way to the secant estimate of the event.
CONTACT_SHORT = 0.999


#: One-sided spring-dampers whose on/off :func:`_rk4_contact_step` locates (``GripperParams.contact_events``):
#: 0, 1 the ball contacts (left, right; App. B "rubber ball force"), 2-5 the gear-tooth faces (left +, left -,
#: right +, right -; App. B "gear force", :func:`_gear_force`), whose force jumps by pg*slip rate on mesh.
N_CONTACTS = 6


@nb.njit(cache=True, inline="always", error_model="numpy")
def _contact_gap(v, c, rg):
    """The part of contact ``c``'s penetration (and its rate) that is linear in the state ``v``, without the
    constant (R of the ball, H of the backlash): a state gives (pen - constant, dpen), a rate vector gives the
    rates of both."""
    if c == 0:
        return v[S.X1] - v[S.XB], v[S.V1] - v[S.VB]
    if c == 1:
        return v[S.XB] - v[S.X2], v[S.VB] - v[S.V2]
    if c == 2:
        return rg * v[S.TH1] - v[S.X1], rg * v[S.W1] - v[S.V1]
    if c == 3:
        return v[S.X1] - rg * v[S.TH1], v[S.V1] - rg * v[S.W1]
    if c == 4:
        return rg * v[S.TH2] - v[S.X2], rg * v[S.W2] - v[S.V2]
    return v[S.X2] - rg * v[S.TH2], v[S.V2] - rg * v[S.W2]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _contact_consts(c, p):
    """(offset, stiffness, damping) of contact ``c``: pen = gap + offset (the ball radius; minus the backlash
    half-width of a gear face)."""
    if c < 2:
        return p[P_R], p[P_K3], p[P_P3]
    return -p[P_H], p[P_KG], p[P_PG]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _contact_phi(x, p, c):
    """Switching function of one-sided contact ``c`` (:data:`N_CONTACTS`): min(pen, k*pen + p*dpen), > 0
    exactly where its force is active (:func:`_contact_forces`: pen > 0 and the unclipped force > 0;
    :func:`_gear_force` likewise per face). Returns (phi, pen, dpen). A ball contact without a ball is -1."""
    if c < 2 and not p[P_BALL] > 0.0:
        return -1.0, -1.0, 0.0
    gap, dpen = _contact_gap(x, c, p[P_RG])
    off, kc, pc = _contact_consts(c, p)
    pen = gap + off
    f = pen * kc + dpen * pc
    return (pen if pen < f else f), pen, dpen


@nb.njit(cache=True, inline="always", error_model="numpy")
def _contact_on(x, p, c):
    phi, _, _ = _contact_phi(x, p, c)
    return phi > 0.0


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _contact_changed(xs, x, k, s, split, p):
    """Did a contact (:data:`N_CONTACTS`) switch on or off between the start ``xs`` of a piece of length ``s``
    and its end ``x``, at the end or (if the piece was not split by a device switch, so that k holds its
    slopes) at one of the RK4 stage states xs + s/2*k1, xs + s/2*k2, xs + s*k3? Returns a bit per contact."""
    rg = p[P_RG]
    bits = 0
    for c in range(N_CONTACTS):
        if c < 2 and not p[P_BALL] > 0.0:
            continue
        on = _contact_on(xs, p, c)
        if _contact_on(x, p, c) != on:
            bits |= 1 << c
            continue
        if split:
            continue
        gap, dpen = _contact_gap(xs, c, rg)
        off, kc, pc = _contact_consts(c, p)
        for j in range(3):
            a = 0.5 * s if j < 2 else s
            dg, dd = _contact_gap(k[j], c, rg)
            pen = gap + off + a * dg
            f = pen * kc + (dpen + a * dd) * pc
            if ((pen if pen < f else f) > 0.0) != on:
                bits |= 1 << c
                break
    return bits


@nb.njit(cache=True, inline="always", error_model="numpy")
def _contact_time(x, dx, p, c, left):
    """Time to the next switch of contact ``c`` from state ``x`` with rates ``dx``: the zero of the
    switching function (:func:`_contact_phi`) extrapolated linearly (the branch that is the min now), capped
    at ``left``; -1 if the rates point away from it (a crossing that curvature brings about)."""
    phi, pen, dpen = _contact_phi(x, p, c)
    _, ddpen = _contact_gap(dx, c, p[P_RG])
    _, kc, pc = _contact_consts(c, p)
    f = pen * kc + dpen * pc
    dphi = dpen if pen < f else dpen * kc + ddpen * pc
    if phi * dphi < 0.0:
        s = -phi / dphi
        if pen < f:
            # the penetration branch: its curvature is known (the relative acceleration), a Newton step on
            # pen + dpen*s + ddpen*s^2/2 = 0 from the linear estimate (error O(s^3))
            d = dpen + ddpen * s
            if d * dpen > 0.0:
                s2 = s - 0.5 * ddpen * s * s / d
                if s2 > 0.0:
                    s = s2
        return s if s < left else left
    if phi == 0.0:
        return 0.0
    return -1.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def _contact_secant(xs, x, p, c, s):
    """``CONTACT_SHORT`` of the secant estimate of contact ``c``'s switch between the start ``xs`` and the end
    ``x`` of a try of length ``s`` that went past it: the earliest zero of the penetration and of the unclipped
    force (each on its own scale) that changed sign; 0 if neither did."""
    _, pen0, dpen0 = _contact_phi(xs, p, c)
    _, pen1, dpen1 = _contact_phi(x, p, c)
    _, kc, pc = _contact_consts(c, p)
    f0 = pen0 * kc + dpen0 * pc
    f1 = pen1 * kc + dpen1 * pc
    out = 0.0
    if pen0 * pen1 < 0.0:
        out = s * pen0 / (pen0 - pen1)
    if f0 * f1 < 0.0:
        sf = s * f0 / (f0 - f1)
        out = sf if (out == 0.0 or sf < out) else out
    return CONTACT_SHORT * out


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _rk4_contact_step(t, x, h, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt, ev):
    """:func:`_rk4_step` with the on/off events of the one-sided contacts (:data:`N_CONTACTS`: ball and gear
    teeth) located inside the step (``GripperParams.contact_events``).

    A contact switches where :func:`_contact_phi` changes sign: touch-down (the force jumps from 0 to p*dpen),
    release at the clip of the damper force, penetration back to 0. An RK4 step whose stages see both sides
    makes an O(h) error there (the stage weights, not the time spent across, set it). A piece in which a
    stage or the end sees a switch is therefore not accepted: the event time is estimated from the rates at
    the start of the piece (:func:`_contact_time`: linear, error O(s^2); with a Newton step on the known
    curvature where the penetration is the branch, O(s^3)) and a piece up to that time is taken if none of its
    stages sees the switch, else a shorter one (:func:`_contact_secant`, just short of the secant estimate
    from the try; at least 1e-3 of the try). Each accepted piece that falls short of the event starts the next
    estimate closer (Newton iteration on the event time, from below), until the event is within
    ``CONTACT_CROSS`` of the step, where a piece of about twice that length steps over it; the rest of the step
    is then integrated (and searched for the next event) as one piece. No stage of a piece longer than that
    integrates across a contact switch. A step without a switch is :func:`_rk4_step` bit for bit.

    Error per event: the estimate leaves a distance d to the event, O(s^2) after one estimate; the piece that
    steps over the last d makes an error of (jump of the rate) * O(d). Iterating to d <= CONTACT_CROSS*h
    (1e-9 of the step) keeps it below RK4's own O(h^5) per step at the envs' steps.

    k: (7, N_STATE) scratch (rows 0-4 :func:`_rk4_step`'s, row 5 the piece's start state). ev (2,): set to
    the largest contact force (left, right) at the ends of the pieces inside the step, i.e. just after each
    located event (the force jumps there, the step points miss it). Returns True if the step was split (at a
    contact or device event).
    """
    xs = k[5]
    tt = t
    left = h
    split = False
    ev[0] = 0.0
    ev[1] = 0.0
    cross = CONTACT_CROSS * h
    for _ in range(MAX_CONTACT_PIECES):
        for i in range(N_STATE):
            xs[i] = x[i]
        sp = _rk4_step(tt, x, left, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt)
        bits = _contact_changed(xs, x, k, left, sp, p)
        if bits == 0:
            return split or sp
        split = True
        # approach the first event from below; each accepted piece ends closer to it, so the next estimate
        # (from there) is better, without integrating the rest of the step in between
        crossed = False
        for j in range(MAX_CONTACT_PIECES):
            # the rates at the start of the piece (k[0] belongs to a device sub-piece if the last was split)
            derivative(tt, xs, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k[0])
            s = left
            ahead = False
            for c in range(N_CONTACTS):
                if bits & (1 << c):
                    sc = _contact_time(xs, k[0], p, c, left)
                    if sc >= 0.0:
                        ahead = True
                        s = sc if sc < s else s
            if not ahead:
                if j > 0:
                    # no longer heading for it (a crossing the curvature brought about): look at the rest again
                    break
                s = 0.5 * left
            if s > 0.999 * left:
                s = 0.5 * left
            accepted = False
            for _ in range(60):
                if not s > cross:
                    break
                for i in range(N_STATE):
                    x[i] = xs[i]
                sp = _rk4_step(tt, x, s, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt)
                over = _contact_changed(xs, x, k, s, sp, p)
                if over == 0:
                    accepted = True
                    break
                # past the event: the secant through the switching functions at the start and the end of the
                # try (its end slightly off: one stage saw the other side for a short time), a little short
                s_new = 0.5 * s
                for c in range(N_CONTACTS):
                    if over & (1 << c):
                        sc = _contact_secant(xs, x, p, c, s)
                        if sc > 0.0:
                            s_new = sc if sc < s_new or s_new == 0.5 * s else s_new
                s_new = s_new if s_new > 1e-3 * s else 1e-3 * s
                s = s_new if s_new < s else 0.5 * s
            if not accepted:
                # the event is within ``cross``: step over it
                s = 2.0 * s + cross
                s = s if s < left else left
                for i in range(N_STATE):
                    x[i] = xs[i]
                _rk4_step(tt, x, s, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt)
                crossed = True
            if p[P_BALL] > 0.0:
                f0, f1 = _contacts(x, p)
                ev[0] = f0 if f0 > ev[0] else ev[0]
                ev[1] = f1 if f1 > ev[1] else ev[1]
            tt += s
            left -= s
            if left <= 0.0:
                return True
            for i in range(N_STATE):
                xs[i] = x[i]
            if crossed:
                break
    # pieces exhausted: integrate the rest
    _rk4_step(tt, x, left, u1, u2, n1, n2, hold1, hold2, use_hold, g, p, k, xt)
    return True


@nb.njit(cache=True, inline="always", error_model="numpy")
def _event_peaks(t, ev, aux):
    """Count the contact forces ``ev`` seen inside a step (:func:`_rk4_contact_step`) in the peak and
    first-impact measures of ``aux``; :func:`_bookkeeping` then adds the end of the step."""
    if ev[0] > aux[A_PK1]:
        aux[A_PK1] = ev[0]
    if ev[1] > aux[A_PK2]:
        aux[A_PK2] = ev[1]
    state = aux[A_FI_STATE]
    if state == 0.0:
        if ev[0] > 0.0 or ev[1] > 0.0:
            aux[A_FI_STATE] = 1.0
            aux[A_FI_SIDE] = 0.0 if ev[0] > 0.0 else 1.0
            aux[A_FI_TIME] = t
            aux[A_FI_PEAK] = ev[0] if ev[0] > 0.0 else ev[1]
    elif state == 1.0:
        f = ev[0] if aux[A_FI_SIDE] == 0.0 else ev[1]
        if f > aux[A_FI_PEAK]:
            aux[A_FI_PEAK] = f


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _bookkeeping(t, x, p, aux):
    """Per-step counters: gear-face switches (chatter), peak contact forces, first impact, divergence."""
    rg, H = p[P_RG], p[P_H]
    for side in range(2):
        slip = rg * x[S.TH1 + side * (S.TH2 - S.TH1)] - x[S.X1 + side * (S.X2 - S.X1)]
        face = 1.0 if slip > H else (-1.0 if slip < -H else 0.0)
        if face != 0.0:
            last = aux[A_FACE1 + side]
            if last != 0.0 and last != face:
                aux[A_SW1 + side] += 1.0
            aux[A_FACE1 + side] = face
    if p[P_BALL] > 0.0:
        fl, fr = _contacts(x, p)
        if fl > aux[A_PK1]:
            aux[A_PK1] = fl
        if fr > aux[A_PK2]:
            aux[A_PK2] = fr
        state = aux[A_FI_STATE]
        if state == 0.0:
            if fl > 0.0 or fr > 0.0:
                aux[A_FI_STATE] = 1.0
                aux[A_FI_SIDE] = 0.0 if fl > 0.0 else 1.0
                aux[A_FI_TIME] = t
                aux[A_FI_PEAK] = fl if fl > 0.0 else fr
        elif state == 1.0:
            f = fl if aux[A_FI_SIDE] == 0.0 else fr
            if f > 0.0:
                if f > aux[A_FI_PEAK]:
                    aux[A_FI_PEAK] = f
            else:
                aux[A_FI_STATE] = 2.0
    total = 0.0
    for i in range(x.shape[0]):
        total += abs(x[i])
    if not (total < DIVERGENCE_LIMIT):  # also catches NaN and inf
        aux[A_DIV] = 1.0
        return True
    return False


@nb.njit(cache=True, error_model="numpy")
def advance(x, h, n_steps, u, noise, g, p, hold_steps, aux, rec_every, rec_x, rec_out, rec_offset=0):
    """Integrate ``n_steps`` fixed RK4 steps of size ``h`` from state ``x`` (in place).

    u: (n_steps, 2) position commands per step (held over the step); noise: (n_steps, 2) sensor noise per
    step, or shape (0, 2) for none; g: gains (6,); p: packed params; hold_steps: control sample period in
    steps (0 = analog); aux: bookkeeping vector (time, hold, counters), updated; rec_every: record every
    this many steps into rec_x (m, 20) and rec_out (m, N_OUT) (rec_every = 0: no recording), the first one
    before step ``rec_offset``. Returns the number of steps taken (< n_steps if it diverged).
    """
    n = x.shape[0]
    slopes = np.empty((7, n))
    xt = np.empty(n)
    scratch = np.empty(n)
    has_noise = noise.shape[0] > 0
    n1 = 0.0
    n2 = 0.0
    use_hold = 1 if hold_steps > 0 else 0
    # contact events located inside the step (GripperParams.contact_events)
    events = p[P_CONTACT_EV] > 0.0
    ev = slopes[6, :2]  # forces inside the step (_rk4_contact_step)
    t = aux[A_TIME]
    j = 0
    for k in range(n_steps):
        u1 = u[k, 0]
        u2 = u[k, 1]
        if has_noise:
            n1 = noise[k, 0]
            n2 = noise[k, 1]
        if use_hold > 0:
            if aux[A_NEXT] <= 0.0:
                c1, c2, _, _, _, _, _, _ = _feedback(x, u1, u2, n1, n2, g, p)
                aux[A_HOLD1] = c1
                aux[A_HOLD2] = c2
                aux[A_NEXT] = hold_steps
            aux[A_NEXT] -= 1.0
        if rec_every > 0 and k >= rec_offset and (k - rec_offset) % rec_every == 0:
            for i in range(n):
                rec_x[j, i] = x[i]
            readout(t, x, u1, u2, n1, n2, aux[A_HOLD1], aux[A_HOLD2], use_hold, g, p, scratch, rec_out[j])
            j += 1
        if events:
            _rk4_contact_step(t, x, h, u1, u2, n1, n2, aux[A_HOLD1], aux[A_HOLD2], use_hold, g, p, slopes, xt,
                              ev)
        else:
            _rk4_step(t, x, h, u1, u2, n1, n2, aux[A_HOLD1], aux[A_HOLD2], use_hold, g, p, slopes, xt)
        t = aux[A_TIME] + (k + 1) * h
        if events:
            _event_peaks(t, ev, aux)
        if _bookkeeping(t, x, p, aux):
            aux[A_TIME] = t
            return k + 1
    aux[A_TIME] = t
    return n_steps


@nb.njit(cache=True, parallel=True, error_model="numpy")
def advance_batch(X, h, n_steps, U, NOISE, G, Pm, hold_steps, AUX):
    """:func:`advance` for N independent grippers (rows of X, U (N, n_steps, 2), NOISE (N, n or 0, 2),
    G (N, 6), Pm (N, N_PARAMS), AUX (N, N_AUX)) in one compiled call, threads over the rows. No recording.
    Rows already flagged diverged are skipped. Returns steps taken per row."""
    N = X.shape[0]
    taken = np.zeros(N, dtype=np.int64)
    empty_x = np.empty((0, N_STATE))
    empty_o = np.empty((0, N_OUT))
    for i in nb.prange(N):
        if AUX[i, A_DIV] > 0.0:
            continue
        taken[i] = advance(X[i], h, n_steps, U[i], NOISE[i], G[i], Pm[i], hold_steps, AUX[i], 0, empty_x,
                           empty_o, 0)
    return taken


@nb.njit(cache=True, error_model="numpy")
def advance_adaptive(x, t_end, h0, h_min, h_max, alpha, bound, scale, u_grid, u_dt, g, p, aux,
                     rec_x, rec_out, rec_t):
    """Brown (1985) App. A: RK4 with the author's step-size rule, eq. (36).

    After each step the figure of merit ``alpha*h^2*max_i |x_pred_i - x_hat_i| / scale_i`` compares the
    second-order predictor x + h*k3 (the argument of k4, eq. (35)) with the fourth-order result x_hat (31);
    above ``bound`` the step is repeated with h/2, below bound/1000 the next h doubles (capped at h_max;
    an accepted step also never exceeds h_max so that samples stay dense). Commands are read from
    ``u_grid`` sampled every ``u_dt``. Records every accepted step; returns when ``t_end`` is reached or the
    record buffers are full, so the caller can continue from ``x``/``aux``. Returns (records written, steps
    taken, steps rejected, next step size).
    """
    n = x.shape[0]
    slopes = np.empty((7, n))
    k3 = slopes[2]
    xt = np.empty(n)
    xn = np.empty(n)
    scratch = np.empty(n)
    events = p[P_CONTACT_EV] > 0.0
    ev = slopes[6, :2]  # forces inside the step (_rk4_contact_step)
    t = aux[A_TIME]
    h = h0
    j = 0
    steps = 0
    rejected = 0
    m = rec_x.shape[0]
    while t < t_end - 1e-15 and j < m:
        iu = int(t / u_dt + 1e-9)
        if iu >= u_grid.shape[0]:
            iu = u_grid.shape[0] - 1
        u1 = u_grid[iu, 0]
        u2 = u_grid[iu, 1]
        for i in range(n):
            rec_x[j, i] = x[i]
        readout(t, x, u1, u2, 0.0, 0.0, 0.0, 0.0, 0, g, p, scratch, rec_out[j])
        rec_t[j] = t
        j += 1
        if h > t_end - t:
            h = t_end - t
        while True:
            for i in range(n):
                xn[i] = x[i]
            if events:
                split = _rk4_contact_step(t, xn, h, u1, u2, 0.0, 0.0, 0.0, 0.0, 0, g, p, slopes, xt, ev)
            else:
                split = _rk4_step(t, xn, h, u1, u2, 0.0, 0.0, 0.0, 0.0, 0, g, p, slopes, xt)
            err = 0.0
            if split:
                # split at a current catch-up or a contact event: k3 belongs to the last piece, no predictor to compare;
                # accept the step without growing h
                err = bound / 1000.0
            else:
                for i in range(n):
                    pred = x[i] + h * k3[i]
                    e = abs(pred - xn[i]) / scale[i]
                    if e > err:
                        err = e
                err *= alpha * h * h
            if err > bound and h > h_min:
                h = max(0.5 * h, h_min)
                rejected += 1
                continue
            break
        for i in range(n):
            x[i] = xn[i]
        t += h
        steps += 1
        if events:
            _event_peaks(t, ev, aux)
        if _bookkeeping(t, x, p, aux):
            break
        if err < bound / 1000.0:
            h = min(2.0 * h, h_max)
    aux[A_TIME] = t
    return j, steps, rejected, h


def new_aux() -> np.ndarray:
    return np.zeros(N_AUX)
