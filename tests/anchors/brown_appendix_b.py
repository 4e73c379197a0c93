"""An independent implementation of Brown's gripper state equation, for the tests only.

Written from M. K. Brown, "A Controlled Impedance Robot Gripper" (AT&T Tech. J. 64(4), 1985;
``shared/seeds/000_daa154b816b95087.txt``): the C listing of Appendix B (``gripper(t, y, dy)``) and the
parameter table of Section IV. It does not import ``impedance_envs.gripper.dynamics`` or its packing: it reads
parameter VALUES field by field from ``GripperParams``/``Gains``/``Ball`` (so that a changed default is seen by
both models) and derives everything else here, in plain Python scalars, integrated by scipy's DOP853 (an
explicit 8th-order Runge-Kutta with error control: neither the core's fixed-step RK4 nor the LSODA of
``impedance_envs.gripper.reference``).

Listing, in this module's names (y[] the listing's 18 states; global x, left finger opens toward -x):

* gear force (both sides): slip s = rg*theta - x; if |s| > H: f1 = (s -+ H)*kg + (rg*w - v)*pg, kept only
  if it pushes toward the touching face; else 0.
* ball force, one-sided: left f2 = max(0, (x1 - xb + R)*k3 + (v1 - vb)*p3) while x1 - xb + R > 0; right
  f3 = max(0, (xb + R - x2)*k3 + (vb - v2)*p3) while xb + R - x2 > 0 (the listing's typos "if =", "fs"
  read as f, f2).
* finger: M dv1/dt = -P v1 + f1 - f2; M dv2/dt = -P v2 + f1' + f3.
* armature: m dw/dt = Km*Ia - p*w - f1*rg.  ball: m3 dvb/dt = f2 - f3.
* RC networks: dy10 = (x1 - y10)/RC, dy11 = (dy10 - y11)/RC (so dy10 estimates the velocity, dy11 the
  acceleration), the same for the right finger (12, 13) and the common mode x1 + x2 (14, 15).
* driver pole: dy16 = (-a dy11 - b dy10 + (c+f)(u1 - x1) - d dy15 - e dy14 + f (u2 - x2) - y16)/1.2e-4 and
  mirrored for dy17 (the listing hard-codes 1.2e-4 s; here ``GripperParams.driver_tau``).

Current devices (the armature current Ia that drives the torque):

``"listing"``: the listing's ``Ia = clip(y16, +-Imax); V = Ra*Ia + La*(Ia - Ia_sv)/dt + Ka*w``, and if
|V| > Vmax: ``V = +-Vmax, Ia = (V + La*Ia_sv/dt - Ka*w)/(Ra + La/dt)`` (an implicit Euler step of the
armature circuit). Its dt -> 0 limit is a hybrid system integrated here with events: TRACKING (Ia equals the
clipped driver output Ic, the voltage it needs is V = Ra*Ic + La*dIc/dt + Ka*w) until |V| reaches Vmax; then
SLEW (V = +-Vmax, La dIa/dt = V - Ra*Ia - Ka*w, the sign that of Ic - Ia) until Ia meets Ic again.

``"first_order"``: a current loop of time constant tau_i (``GripperParams.current_loop_tau``): the driver
applies the voltage that would bring Ia to Ic with dIa/dt = (Ic - Ia)/tau_i, clipped to +-Vmax:
V = clip(Ra*Ic + Ka*w + La*(Ic - Ia)/tau_i), La dIa/dt = V - Ra*Ia - Ka*w.

Initial state (Sec. IV): fingers at rest at the given positions (default fully open, +-3.175 cm), each
motor angle x/rg (gear centred in its backlash), RC networks at their steady state, driver and currents 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

FULLY_OPEN_M = 0.0635 / 2.0  # Sec. IV: "opened to a width of 6.35 cm"

# Hysteresis of the listing device's switching conditions: a switch leaves the state exactly on the switching
# surface, and without a margin the next segment would see its own start as a crossing (a zero-length loop at
# a tangency, e.g. current held at Imax while the back-EMF slowly raises the needed voltage to Vmax). The
# margins are far below the solver's tolerances (1e-9 A against currents of amperes).
EPS_V = 1e-7
EPS_I = 1e-9

# state layout of this module: the listing's 18 states, then the two armature currents
N = 20
IA1, IA2 = 18, 19


@dataclass
class Result:
    """Samples of a run: time (n,), state (n, 20), and the output equation at each sample."""

    time: np.ndarray
    state: np.ndarray
    contact_force: np.ndarray  # (n, 2) f2 (left on ball), f3 (right on ball)
    gear_force: np.ndarray  # (n, 2)
    current: np.ndarray  # (n, 2) armature currents
    voltage: np.ndarray  # (n, 2)
    events: int  # mode switches of the listing device

    @property
    def finger_position(self):
        return self.state[:, [0, 4]]

    @property
    def motor_angle(self):
        return self.state[:, [2, 6]]

    @property
    def ball_position(self):
        return self.state[:, 8]


class Model:
    """Brown's state equation for one set of parameter values, gains, ball and step command."""

    def __init__(self, params, gains, ball, reference=(0.0, 0.0), device="listing"):
        if device not in ("listing", "first_order"):
            raise ValueError(f"device must be 'listing' or 'first_order', got {device!r}")
        self.device = device
        pr = params
        # Sec. IV table (motor, rack and pinion, finger), App. B (kg, pg, driver pole), Sec. IV (limits)
        self.Ra = float(pr.armature_resistance)
        self.La = float(pr.armature_inductance)
        self.Ka = float(pr.emf_constant)
        self.Km = float(pr.torque_constant)
        self.m = float(pr.armature_inertia)
        self.p = float(pr.armature_damping)
        self.rg = float(pr.pinion_radius)
        self.H = float(pr.backlash)
        self.kg = float(pr.gear_stiffness)
        self.pg = float(pr.gear_damping)
        self.M = float(pr.finger_mass)
        self.P = float(pr.finger_damping)
        self.RC = float(pr.differentiator_tau)
        self.Td = float(pr.driver_tau)
        self.Ti = float(pr.current_loop_tau)
        self.Vmax = float(pr.voltage_limit)
        self.Imax = float(pr.current_limit)
        self.a, self.b, self.c = float(gains.a), float(gains.b), float(gains.c)
        self.d, self.e, self.f = float(gains.d), float(gains.e), float(gains.f)
        if ball is None:
            self.has_ball = False
            self.R = self.k3 = self.p3 = 0.0
            self.m3 = 1.0
            self.xb0 = 0.0
        else:
            self.has_ball = True
            self.R, self.m3 = float(ball.radius), float(ball.mass)
            self.k3, self.p3 = float(ball.stiffness), float(ball.damping)
            self.xb0 = float(ball.position)
        self.u1, self.u2 = float(reference[0]), float(reference[1])
        # listing-device mode per side: 0 tracking, +1/-1 slewing at +-Vmax
        self.mode = [0, 0]

    # --- the listing's pieces ---------------------------------------------------------------------------
    def gear(self, s, sdot):
        H = self.H
        if s > H:
            f1 = (s - H) * self.kg + sdot * self.pg
            return max(0.0, f1)
        if s < -H:
            f1 = (s + H) * self.kg + sdot * self.pg
            return min(0.0, f1)
        return 0.0

    def ball_forces(self, y):
        if not self.has_ball:
            return 0.0, 0.0
        f2 = f3 = 0.0
        pen = y[0] - y[8] + self.R
        if pen > 0.0:
            f2 = pen * self.k3 + (y[1] - y[9]) * self.p3
            f2 = max(0.0, f2)
        pen = y[8] + self.R - y[4]
        if pen > 0.0:
            f3 = pen * self.k3 + (y[9] - y[5]) * self.p3
            f3 = max(0.0, f3)
        return f2, f3

    def electronics(self, y):
        """dy[10..17] of the listing."""
        iRC = 1.0 / self.RC
        d10 = (y[0] - y[10]) * iRC
        d11 = (d10 - y[11]) * iRC
        d12 = (y[4] - y[12]) * iRC
        d13 = (d12 - y[13]) * iRC
        d14 = ((y[0] + y[4]) - y[14]) * iRC
        d15 = (d14 - y[15]) * iRC
        a, b, c, d, e, f = self.a, self.b, self.c, self.d, self.e, self.f
        cmd1 = -a * d11 - b * d10 + (c + f) * (self.u1 - y[0]) - d * d15 - e * d14 + f * (self.u2 - y[4])
        cmd2 = -a * d13 - b * d12 + (c + f) * (self.u2 - y[4]) - d * d15 - e * d14 + f * (self.u1 - y[0])
        d16 = (cmd1 - y[16]) / self.Td
        d17 = (cmd2 - y[17]) / self.Td
        return d10, d11, d12, d13, d14, d15, d16, d17

    def clipped(self, i):
        return i if abs(i) <= self.Imax else math.copysign(self.Imax, i)

    def ic_rate(self, i, di):
        """d/dt of clip(y16, +-Imax)."""
        return di if abs(i) < self.Imax else 0.0

    def tracking_voltage(self, y, side, drv):
        """The voltage the listing device needs to keep Ia on the clipped driver output."""
        i = y[16 + side]
        w = y[3 + 4 * side]
        return self.Ra * self.clipped(i) + self.La * self.ic_rate(i, drv[6 + side]) + self.Ka * w

    def armature(self, y, side, drv):
        """(Ia, V, dIa/dt) of one side for the current device and mode."""
        i = y[16 + side]
        w = y[3 + 4 * side]
        ic = self.clipped(i)
        if self.device == "first_order":
            v = self.Ra * ic + self.Ka * w + self.La * (ic - y[IA1 + side]) / self.Ti
            v = max(-self.Vmax, min(self.Vmax, v))
            ia = y[IA1 + side]
            return ia, v, (v - self.Ra * ia - self.Ka * w) / self.La
        s = self.mode[side]
        if s == 0:
            dic = self.ic_rate(i, drv[6 + side])
            return ic, self.Ra * ic + self.La * dic + self.Ka * w, dic
        ia = y[IA1 + side]
        v = s * self.Vmax
        return ia, v, (v - self.Ra * ia - self.Ka * w) / self.La

    def rhs(self, t, y):
        dy = [0.0] * N
        rg = self.rg
        drv = self.electronics(y)
        f2, f3 = self.ball_forces(y)
        # left finger system
        f1 = self.gear(rg * y[2] - y[0], rg * y[3] - y[1])
        dy[0] = y[1]
        dy[1] = (-self.P * y[1] + f1 - f2) / self.M
        ia1, _, dia1 = self.armature(y, 0, drv)
        dy[2] = y[3]
        dy[3] = (self.Km * ia1 - self.p * y[3] - f1 * rg) / self.m
        # right finger system
        f1 = self.gear(rg * y[6] - y[4], rg * y[7] - y[5])
        dy[4] = y[5]
        dy[5] = (-self.P * y[5] + f1 + f3) / self.M
        ia2, _, dia2 = self.armature(y, 1, drv)
        dy[6] = y[7]
        dy[7] = (self.Km * ia2 - self.p * y[7] - f1 * rg) / self.m
        # ball
        dy[8] = y[9]
        dy[9] = (f2 - f3) / self.m3
        dy[10:18] = drv
        dy[IA1] = dia1
        dy[IA2] = dia2
        return dy

    def outputs(self, y):
        rg = self.rg
        drv = self.electronics(y)
        f2, f3 = self.ball_forces(y)
        g1 = self.gear(rg * y[2] - y[0], rg * y[3] - y[1])
        g2 = self.gear(rg * y[6] - y[4], rg * y[7] - y[5])
        ia1, v1, _ = self.armature(y, 0, drv)
        ia2, v2, _ = self.armature(y, 1, drv)
        return (f2, f3), (g1, g2), (ia1, ia2), (v1, v2)

    def initial_state(self, left=-FULLY_OPEN_M, right=FULLY_OPEN_M):
        y = [0.0] * N
        y[0], y[4] = left, right
        y[2], y[6] = left / self.rg, right / self.rg
        y[8] = self.xb0
        y[10], y[12], y[14] = left, right, left + right
        return y

    # --- hybrid integration of the listing device ---------------------------------------------------------
    def _events(self):
        evs = []
        for side in (0, 1):
            def ev(t, y, side=side):
                y = list(y)
                s = self.mode[side]
                if s == 0:  # tracking ends when the needed voltage reaches the limit
                    return self.Vmax + EPS_V - abs(self.tracking_voltage(y, side, self.electronics(y)))
                # slewing ends when the current meets the clipped driver output
                return s * (self.clipped(y[16 + side]) - y[IA1 + side]) + EPS_I
            ev.terminal = True
            ev.direction = -1
            evs.append(ev)
        return evs

    def _enter(self, y, side):
        """Set the mode of one side at a point: tracking if the needed voltage fits, else slew toward Ic."""
        v = self.tracking_voltage(y, side, self.electronics(y))
        if abs(v) <= self.Vmax:
            self.mode[side] = 0
            y[IA1 + side] = self.clipped(y[16 + side])
        else:
            self.mode[side] = 1 if v > 0 else -1
            y[IA1 + side] = self.clipped(y[16 + side])

    def _check(self, y, side):
        """Make the mode of one side consistent with the state where a segment starts."""
        if self.mode[side] == 0:
            v = self.tracking_voltage(y, side, self.electronics(y))
            if abs(v) > self.Vmax + 0.5 * EPS_V:
                self.mode[side] = 1 if v > 0 else -1
                y[IA1 + side] = self.clipped(y[16 + side])
        elif self.mode[side] * (self.clipped(y[16 + side]) - y[IA1 + side]) < -0.5 * EPS_I:
            self._enter(y, side)

    def run(self, duration, sample_times, rtol=1e-10, atol_scale=1e-10, initial=None, max_events=20000):
        y = self.initial_state(*(initial or (-FULLY_OPEN_M, FULLY_OPEN_M)))
        rg = self.rg
        scale = np.array([1e-2, 1.0, 1e-2 / rg, 1.0 / rg] * 2 + [1e-2, 1.0] + [1e-2, 1.0] * 3 + [1.0] * 4)
        atol = atol_scale * scale
        sample_times = np.asarray(sample_times, dtype=float)
        out_y = np.empty((len(sample_times), N))
        out_o = np.empty((len(sample_times), 8))
        t = 0.0
        events = 0
        if self.device == "listing":
            for side in (0, 1):
                self._enter(y, side)
        while t < duration:
            evs = self._events() if self.device == "listing" else None
            sol = solve_ivp(self.rhs, (t, duration), y, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
                            events=evs)
            if sol.status == -1:
                raise RuntimeError(f"DOP853 failed at t = {t}: {sol.message}")
            t_end = sol.t[-1]
            sel = (sample_times >= t) & (sample_times <= t_end)
            if sel.any():
                ys = sol.sol(sample_times[sel]).T
                out_y[sel] = ys
                out_o[sel] = [self._flat_outputs(list(yy)) for yy in ys]
            y = list(sol.y[:, -1])
            t = t_end
            if sol.status == 1:
                events += 1
                if events > max_events:
                    raise RuntimeError("listing device: too many mode switches")
                for side in (0, 1):
                    if len(sol.t_events[side]):
                        # the side whose event fired switches (the root lies within the solver's tolerance)
                        if self.mode[side] == 0:
                            v = self.tracking_voltage(y, side, self.electronics(y))
                            self.mode[side] = 1 if v > 0 else -1
                            y[IA1 + side] = self.clipped(y[16 + side])
                        else:
                            self._enter(y, side)
                    else:
                        # the other side may sit on its own switching point at the same instant (a symmetric
                        # closure switches both): an event that starts at or past zero would go unseen
                        self._check(y, side)
        return Result(time=sample_times, state=out_y, contact_force=out_o[:, 0:2], gear_force=out_o[:, 2:4],
                      current=out_o[:, 4:6], voltage=out_o[:, 6:8], events=events)

    # --- the listing's device taken literally, on a fixed step ----------------------------------------------
    def run_literal(self, duration, dt, sample_every):
        """The listing as printed: fixed-step RK4 (App. A (31)-(35)) of size ``dt`` with the current of each
        stage from ``Ia = clip(y16)``, ``V = Ra*Ia + La*(Ia - Ia_sv)/dt + Ka*w`` and, beyond +-Vmax, the implicit
        Euler current; ``Ia_sv`` is the current at the end of the previous step. Its dt -> 0 limit is the
        hybrid of :meth:`run`. Returns (times, finger positions, currents) every ``sample_every`` steps."""
        if self.device != "listing":
            raise ValueError("run_literal is the listing device")
        La, Ra, Ka, Vmax = self.La, self.Ra, self.Ka, self.Vmax
        sv = [0.0, 0.0]

        def current(y, side):
            w = y[3 + 4 * side]
            ia = self.clipped(y[16 + side])
            v = Ra * ia + La * (ia - sv[side]) / dt + Ka * w
            if abs(v) > Vmax:
                v = math.copysign(Vmax, v)
                ia = (v + La * sv[side] / dt - Ka * w) / (Ra + La / dt)
            return ia

        def f(y):
            y = list(y)
            y[IA1], y[IA2] = current(y, 0), current(y, 1)
            dy = self._rhs_given_current(y)
            return np.array(dy)

        y = np.array(self.initial_state(), dtype=float)
        n = round(duration / dt)
        ts, xs, cs = [], [], []
        for k in range(n + 1):
            if k % sample_every == 0:
                ts.append(k * dt)
                xs.append((y[0], y[4]))
                cs.append((current(list(y), 0), current(list(y), 1)))
            if k == n:
                break
            k1 = f(y)
            k2 = f(y + 0.5 * dt * k1)
            k3 = f(y + 0.5 * dt * k2)
            k4 = f(y + dt * k3)
            y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            sv = [current(list(y), 0), current(list(y), 1)]
        return np.array(ts), np.array(xs), np.array(cs)

    def _rhs_given_current(self, y):
        """rhs with the armature currents given in y[18], y[19] (used by :meth:`run_literal`)."""
        dy = [0.0] * N
        rg = self.rg
        drv = self.electronics(y)
        f2, f3 = self.ball_forces(y)
        f1 = self.gear(rg * y[2] - y[0], rg * y[3] - y[1])
        dy[0] = y[1]
        dy[1] = (-self.P * y[1] + f1 - f2) / self.M
        dy[2] = y[3]
        dy[3] = (self.Km * y[IA1] - self.p * y[3] - f1 * rg) / self.m
        f1 = self.gear(rg * y[6] - y[4], rg * y[7] - y[5])
        dy[4] = y[5]
        dy[5] = (-self.P * y[5] + f1 + f3) / self.M
        dy[6] = y[7]
        dy[7] = (self.Km * y[IA2] - self.p * y[7] - f1 * rg) / self.m
        dy[8] = y[9]
        dy[9] = (f2 - f3) / self.m3
        dy[10:18] = drv
        return dy

    def _flat_outputs(self, y):
        (f2, f3), (g1, g2), (i1, i2), (v1, v2) = self.outputs(y)
        return (f2, f3, g1, g2, i1, i2, v1, v2)


def simulate_independent(duration, gains, ball, reference, params, device, sample_interval=2e-5, **kw):
    """Run the independent model, sampled every ``sample_interval`` from 0 to ``duration``."""
    n = round(duration / sample_interval)
    times = np.minimum(np.arange(n + 1) * sample_interval, duration)
    return Model(params, gains, ball, reference, device).run(duration, times, **kw)
