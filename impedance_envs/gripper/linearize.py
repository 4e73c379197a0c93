"""Linearisation of the gripper model at a static grip: equilibrium, Jacobian, eigenvalues, stability margin.

The state equation is :func:`impedance_envs.gripper.dynamics.derivative` (Brown 1985, App. B), the one source
of the physics; nothing here re-derives it. With the listing's current device (the default) the armature
current tracks its command at a static grip (slew deficit e = 0, states 18, 19), so the linear model is the
derivative restricted to the other 18 states with e held at 0: in tracking mode the current is not a state
(dynamics module docstring). With ``current_model="first_order"`` all 20 states are dynamic.

Used to map where acceleration feedback (negative ``a``, Sec. II (17)) makes the grip ring, decay or grow:
:func:`critical_acceleration_gain` bisects on the largest real part of the eigenvalues.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.layout import S
from impedance_envs.gripper.params import Ball, Gains, GripperParams
from impedance_envs.gripper.sim import simulate

#: Finite-difference scales per state (1 cm, 1 m/s, their angular equivalents at rg = 8.1 mm, 1 A); the
#: Jacobian's central differences step 1e-7 of these.
_SCALE = np.array([1e-2, 1.0, 1.0, 100.0] * 2 + [1e-2, 1.0] + [1e-2, 1.0] * 3 + [1.0] * 4)
FD_STEP = 1e-7


@dataclass
class Linearization:
    """The linear model at a static grip. ``states`` are the indices of the dynamic states (A acts on them)."""

    equilibrium: np.ndarray  #: full 20-state equilibrium
    states: np.ndarray
    jacobian: np.ndarray
    eigenvalues: np.ndarray  #: sorted by decreasing real part
    grip_force: float  #: mean contact force at the equilibrium [N]

    @property
    def least_damped(self) -> complex:
        """Eigenvalue with the largest real part (of an oscillatory pair: the one with Im >= 0)."""
        top = self.eigenvalues[0]
        return complex(top.real, abs(top.imag))

    @property
    def stiffest(self) -> complex:
        """Eigenvalue of largest modulus (what bounds an explicit integrator's step)."""
        return complex(self.eigenvalues[np.argmax(np.abs(self.eigenvalues))])


def dynamic_states(params: GripperParams) -> np.ndarray:
    """Indices of the states that are dynamic at a static grip (module docstring)."""
    if params.current_model == "listing":
        return np.array([i for i in range(dyn.N_STATE) if i not in (S.SLEW1, S.SLEW2)])
    return np.arange(dyn.N_STATE)


def _rhs(params, ball, gains, commands):
    p = dyn.pack_params(params, ball)
    g = gains.quantized(params).to_array()
    u1, u2 = (float(v) for v in commands)
    idx = dynamic_states(params)
    dx = np.empty(dyn.N_STATE)

    def full(z):
        x = np.zeros(dyn.N_STATE)
        x[idx] = z
        return x

    def f(z):
        dyn.derivative(0.0, full(z), u1, u2, 0.0, 0.0, 0.0, 0.0, 0, g, p, dx)
        return dx[idx].copy()
    return f, full, idx, p, g


def static_grip(params: GripperParams, gains: Gains, ball: Ball, commands=(0.0, 0.0), settle: float = 0.3,
                start: np.ndarray | None = None) -> np.ndarray:
    """Static equilibrium (20 states) of the gripper closed on ``ball`` under constant ``commands``: a closing
    run of ``settle`` seconds (from fully open, Sec. IV set-up) with the critically damped gains of ``gains``
    but no acceleration feedback (the equilibrium does not depend on a: the estimates are 0 at rest), then
    Newton (scipy ``root``, hybr) on dx/dt = 0. ``start`` skips the run. Raises RuntimeError if it fails."""
    f, full, idx, p, g = _rhs(params, ball, gains, commands)
    if start is None:
        tr = simulate(settle, gains.replace(a=0.0), ball, tuple(commands), params, sample_interval=2e-5)
        start = tr.state[-1]
    z0 = np.asarray(start, dtype=float)[idx]
    sol = root(lambda z: f(z * _SCALE[idx]) / _SCALE[idx], z0 / _SCALE[idx], method="hybr",
               options={"xtol": 1e-13})
    x = full(sol.x * _SCALE[idx])
    resid = np.abs(f(x[idx]) / _SCALE[idx]).max()
    if not (sol.success or resid < 1e-6):
        raise RuntimeError(f"static grip not found: {sol.message} (residual {resid:.3g})")
    return x


def linearize(params: GripperParams, gains: Gains, ball: Ball, commands=(0.0, 0.0),
              equilibrium: np.ndarray | None = None) -> Linearization:
    """Jacobian of the state equation at the static grip by central differences, and its eigenvalues."""
    x = static_grip(params, gains, ball, commands) if equilibrium is None else equilibrium
    f, full, idx, p, g = _rhs(params, ball, gains, commands)
    z = x[idx]
    n = len(idx)
    J = np.empty((n, n))
    for j in range(n):
        hstep = FD_STEP * _SCALE[idx[j]]
        zp, zm = z.copy(), z.copy()
        zp[j] += hstep
        zm[j] -= hstep
        J[:, j] = (f(zp) - f(zm)) / (2.0 * hstep)
    ev = np.linalg.eigvals(J)
    ev = ev[np.lexsort((-np.abs(ev.imag), -ev.real))]
    out = np.empty(dyn.N_OUT)
    dyn.readout(0.0, x, float(commands[0]), float(commands[1]), 0.0, 0.0, 0.0, 0.0, 0, g, p,
                np.empty(dyn.N_STATE), out)
    return Linearization(x, idx, J, ev, 0.5 * (out[dyn.O_FL] + out[dyn.O_FR]))


def max_real_part(params: GripperParams, gains: Gains, ball: Ball, commands=(0.0, 0.0),
                  equilibrium: np.ndarray | None = None) -> float:
    return float(linearize(params, gains, ball, commands, equilibrium).eigenvalues[0].real)


def critical_acceleration_gain(params: GripperParams, gains: Gains, ball: Ball, commands=(0.0, 0.0),
                               a_stable: float = 0.0, a_unstable: float | None = None,
                               tol: float = 1e-5) -> float:
    """The acceleration gain a (negative: positive acceleration feedback) at which the static grip loses
    stability: bisection on the largest real part of the eigenvalues between ``a_stable`` (stable) and
    ``a_unstable`` (default: the a that cancels the whole effective mass, Sec. II (17), where the grip cannot
    be stable). Returns NaN if ``a_stable`` is already unstable."""
    x = static_grip(params, gains, ball, commands)
    if a_unstable is None:
        a_unstable = -0.999 * params.effective_mass / params.force_per_amp

    def unstable(a):
        return max_real_part(params, gains.replace(a=a), ball, commands, x) > 0.0
    if unstable(a_stable):
        return math.nan
    if not unstable(a_unstable):
        return a_unstable
    lo, hi = a_stable, a_unstable
    while abs(hi - lo) > tol:
        mid = 0.5 * (lo + hi)
        if unstable(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def ring_down(time: np.ndarray, signal: np.ndarray) -> tuple[float, float]:
    """(damped angular frequency [rad/s], decay time constant [s]) of a decaying oscillation about its mean:
    frequency from the zero crossings, decay from a straight-line fit of log |peak| per half cycle."""
    d = np.asarray(signal) - np.mean(signal)
    s = np.sign(d)
    idx = np.flatnonzero(s[1:] * s[:-1] < 0)
    if idx.size < 4:
        raise ValueError("ring_down: fewer than four zero crossings")
    tc = time[idx] - d[idx] * (time[idx + 1] - time[idx]) / (d[idx + 1] - d[idx])
    wd = math.pi / float(np.mean(np.diff(tc)))
    peaks = np.array([np.abs(d[idx[i]:idx[i + 1] + 1]).max() for i in range(idx.size - 1)])
    tp = 0.5 * (tc[:-1] + tc[1:])
    slope = np.polyfit(tp, np.log(peaks), 1)[0]
    return wd, (-1.0 / slope if slope < 0 else math.inf)



def grip_commands(params: GripperParams, ball: Ball, force: float, c: float) -> tuple[float, float]:
    """Position commands that squeeze ``ball`` with ``force`` [N] at position gain ``c`` (symmetric static
    grip, App. B dy[16]: the command sits force/(c Km/rg) inside each finger, which is force/k3 inside the
    ball's surface)."""
    kf = params.force_per_amp
    d = force / ball.stiffness + force / (c * kf)
    return ball.position - ball.radius + d, ball.position + ball.radius - d


@dataclass
class StabilityMap:
    stiffness: np.ndarray  #: ball contact stiffness [N/m] (columns)
    force: np.ndarray  #: grip force [N] (rows)
    critical_a: np.ndarray  #: (force, stiffness) critical acceleration gain [A s^2/m]; NaN where not a grip
    damping_time: np.ndarray  #: -1/max Re(lambda) at ``a`` [s] (negative: growth time of an unstable grip)
    frequency: np.ndarray  #: |Im| of the least-damped eigenvalue at ``a`` [Hz]
    a: float
    notes: str = ""


def stability_map(stiffness=None, force=(2.0, 5.0, 10.0, 20.0), a: float = -0.11,
                  params: GripperParams = GripperParams(differentiator_tau=1e-4), c: float = 500.0,
                  b: float | None = None, ball: Ball = Ball(radius=0.01, mass=0.5, damping=1.0, position=0.0),
                  max_penetration: float = 0.5) -> StabilityMap:
    """Critical acceleration gain, and the decay time and ring frequency of the grip at ``a``, over ball
    stiffness and grip force (the GripperGrasp-v0 ranges; its differentiators, 100 us, and baseline gains
    c = 500 A/m, b from eq. (29)). Grips that would press the ball deeper than ``max_penetration`` of its
    radius (the env's cap) are NaN. Default stiffness: 9 log-spaced values over 1e2-1e6 N/m."""
    from impedance_envs.gripper.params import critical_velocity_gain

    stiffness = np.logspace(2, 6, 9) if stiffness is None else stiffness
    b = critical_velocity_gain(c, params) if b is None else b
    ks, fs = np.asarray(stiffness, float), np.asarray(force, float)
    crit = np.full((len(fs), len(ks)), np.nan)
    tau = np.full_like(crit, np.nan)
    freq = np.full_like(crit, np.nan)
    for j, k in enumerate(ks):
        bk = Ball(radius=ball.radius, mass=ball.mass, stiffness=float(k), damping=ball.damping,
                  position=ball.position)
        for i, f in enumerate(fs):
            if f > max_penetration * k * ball.radius:
                continue
            u = grip_commands(params, bk, float(f), c)
            g = Gains(b=b, c=c)
            x = static_grip(params, g, bk, u, settle=max(0.3, 40.0 / math.sqrt(k)))
            lin = linearize(params, g.replace(a=a), bk, u, x)
            top = lin.least_damped
            tau[i, j] = -1.0 / top.real
            freq[i, j] = abs(top.imag) / (2 * math.pi)
            crit[i, j] = critical_acceleration_gain(params, g, bk, u)
    return StabilityMap(ks, fs, crit, tau, freq, a,
                        notes=f"RC = {params.differentiator_tau * 1e6:g} us, c = {c:g} A/m, b = {b:.2f} A s/m, ball "
                              f"r = {ball.radius * 100:g} cm, {ball.mass:g} kg, {ball.damping:g} N s/m, centred")
