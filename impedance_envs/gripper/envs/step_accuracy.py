"""Accuracy harness of the gripper envs' physics step against LSODA (benchmarks/gripper_step_accuracy.py runs
it over the corners of the object distributions; tests/test_gripper_envs.py over a few of them).

An env runs at a fine step and its applied commands and gains of every agent period are recorded
(:func:`record_inputs`); the sequence is replayed open loop through the env's physics, one
:func:`impedance_envs.gripper.dynamics.advance` per period as :mod:`~impedance_envs.gripper.envs.kernel`
calls it (:func:`replay`), and through :func:`impedance_envs.gripper.reference.simulate_lsoda` with the same
piecewise-constant inputs; :func:`compare` gives the peak-force, first-impact and position errors.
"""

from __future__ import annotations

import math

import numpy as np

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.envs.grasp import GripperGraspEnv
from impedance_envs.gripper.envs.position import GripperPositionEnv
from impedance_envs.gripper.envs.transport import GripperTransportEnv
from impedance_envs.gripper.layout import S, T
from impedance_envs.gripper.metrics import first_impact
from impedance_envs.gripper.params import Ball

FINE_STEP = 5e-6
#: LSODA sample interval [s]
GRID = 5e-6
#: accuracy bound of the env step (performance plan): peak contact force and position against LSODA
FORCE_BOUND = 5e-3
POSITION_BOUND = 5e-5

ACTIONS = {"baseline": 0.0, "stiff": 1.0, "soft": -1.0}


def _action(env, kind: str) -> np.ndarray:
    """Residual action: baseline = 0; stiff: a toward a_min (-1), b, c, e, f at +1; soft the opposite."""
    s = ACTIONS[kind]
    a = np.full(env.action_space.shape, s, dtype=np.float32)
    names = env.core.action_names
    if "a" in names:
        a[names.index("a")] = -s  # more acceleration feedback (a more negative) is the "stiff" side
    return a


def grasp_corners(transport: bool = False):
    """(label, reset options) at the corners of the GripperGrasp-v0 / -Transport-v0 object distribution."""
    out = []
    for r in (0.005, 0.025):
        for m in (0.05, 1.0):
            for k in (1e2, 1e6):
                for p in (0.01, 100.0):
                    for f in (2.0, 20.0):
                        # off centre by the range's 1 cm, or as far as the open fingers allow (the env's clip)
                        pos = 0.0 if transport else min(0.01, 0.03175 - r - 1e-3)
                        ball = dict(radius=r, mass=m, stiffness=k, damping=p, position=pos)
                        f = min(f, 0.5 * k * r)  # the env's feasibility cap
                        opts = {"ball": ball, "target_force": f}
                        label = f"r={r * 100:g}cm m={m:g}kg k={k:.0e} p={p:g} F={f:g}N"
                        if transport:
                            opts.update(acceleration=20.0, frequency=20.0)
                        out.append((label, opts))
    # the feasibility cap makes both force corners equal on the soft small balls: keep one
    seen, uniq = set(), []
    for label, opts in out:
        if label not in seen:
            seen.add(label)
            uniq.append((label, opts))
    return uniq


def position_corners():
    out = []
    for s in (-0.03175, -0.005):
        for t in (-0.03175, -0.002):
            if s == t:
                continue
            out.append((f"start={s * 100:g}cm target={t * 100:g}cm", {"start": (s, -s), "target": (t, -t)}))
    return out


ENVS = {
    "grasp": (GripperGraspEnv, grasp_corners, None),
    "transport": (GripperTransportEnv, lambda: grasp_corners(True), 0.02),
    "position": (GripperPositionEnv, position_corners, 0.1),
}


def record_inputs(cls, opts, action_kind, window, after=0.02):
    """Run the env at FINE_STEP and return (x0, packed params, per-period t, U, G, params, ball, window)."""
    # the LSODA reference covers the noiseless model: GripperPosition-v0's 90 dB sensor noise is turned off
    env = cls(physics_step=FINE_STEP, duration=0.5 if window is None else window,
              params=cls.default_params.replace(sensor_snr_db=math.inf))
    env.reset(seed=0, options=opts)
    core = env.core
    x0 = core.X[0].copy()
    p = core.P[0].copy()
    act = _action(env, action_kind)
    period = core.period
    rows = []
    n = core.n_steps
    t_fi = None
    for k in range(n):
        env.step(act)
        rows.append(core.APPLIED[0].copy())
        if window is None and t_fi is None and core.TASK[0, T.FI_STATE] >= 1.0:
            t_fi = core.TASK[0, T.FI_TIME]
        if window is None and t_fi is not None and (k + 1) * period >= t_fi + after:
            break
    applied = np.array(rows)
    t = np.arange(len(applied)) * period
    ep = env.episode
    ball = Ball(**ep["ball_dict"]) if ep.get("ball_dict") else None
    params = env.params
    if "acceleration" in ep:
        params = params.replace(arm_acceleration=ep["acceleration"], arm_frequency=ep["frequency"])
    assert np.array_equal(dyn.pack_params(params, ball), p), "packed parameters differ from the env's"
    return x0, p, t, applied[:, :2], applied[:, 2:], params, ball, len(applied) * period


def replay(x0, p, t, U, G, h, period):
    """The env's physics (one dyn.advance per agent period, commands held) at step h, every step recorded.
    Returns (step times, states, contact forces at the step points, first-impact peak, peak contact force),
    the peaks as the env measures them (aux)."""
    n = dyn.steps_per_period(period, h, "period", "h")
    x = x0.copy()
    aux = dyn.new_aux()
    xs = np.empty((len(t) * n + 1, dyn.N_STATE))
    fs = np.empty((len(t) * n + 1, 2))
    rec_o = np.empty((n, dyn.N_OUT))
    noise = np.zeros((0, 2))
    peak = 0.0
    for k in range(len(t)):
        u = np.repeat(U[k][None], n, axis=0)
        aux[dyn.A_PK1] = aux[dyn.A_PK2] = 0.0
        taken = dyn.advance(x, h, n, u, noise, G[k].copy(), p, 0, aux, 1, xs[k * n:(k + 1) * n], rec_o, 0)
        if taken < n:
            return None
        fs[k * n:(k + 1) * n] = rec_o[:, [dyn.O_FL, dyn.O_FR]]
        # the env's per-period peak (at its step points; with contact_events also just after each event)
        peak = max(peak, aux[dyn.A_PK1], aux[dyn.A_PK2])
    xs[-1] = x
    o = np.empty(dyn.N_OUT)
    dyn.readout(aux[dyn.A_TIME], x, U[-1, 0], U[-1, 1], 0, 0, 0, 0, 0, G[-1].copy(), p, np.empty(dyn.N_STATE), o)
    fs[-1] = o[[dyn.O_FL, dyn.O_FR]]
    fi = aux[dyn.A_FI_PEAK] if aux[dyn.A_FI_STATE] >= 1.0 else 0.0
    return np.arange(len(xs)) * h, xs, fs, fi, peak


def refined_peak(f, t=None):
    """Peak of a sampled signal, refined by the parabola through the largest sample and its neighbours where
    that is a smooth maximum: both neighbours in contact (> 0) and, with the sample times ``t``, equally
    spaced. A damped contact's force jumps at touch-down and its largest value is the first sample after it
    (a parabola through the sample before the jump would overshoot it by up to 12.5 %)."""
    i = int(np.argmax(f))
    if 0 < i < len(f) - 1:
        a, b, c = f[i - 1], f[i], f[i + 1]
        den = a - 2 * b + c
        even = t is None or abs((t[i + 1] - t[i]) - (t[i] - t[i - 1])) <= 1e-6 * (t[i + 1] - t[i - 1])
        if den < 0 and a > 0 and c > 0 and even:
            return b - 0.125 * (c - a) ** 2 / den
    return float(f[i])


def compare(ref, run):
    t_r, x_r, f_r = ref.time, ref.state, ref.contact_force
    t, xs, fs, fi, peak = run
    # positions at the run's step points against the reference linearly interpolated between its 5 us samples
    # (interpolation error ~ acceleration * (5 us)^2 / 8 < 0.05 um here)
    ok = t <= t_r[-1] + 1e-12
    dpos = max(np.abs(xs[ok, j] - np.interp(t[ok], t_r, x_r[:, j])).max() for j in (S.X1, S.X2, S.XB))
    out = {"pos": float(dpos)}
    pk_ref = max(refined_peak(f_r[:, 0], t_r), refined_peak(f_r[:, 1], t_r))
    if pk_ref > 0:
        out["peak"] = abs(peak - pk_ref) / pk_ref
        fi_ref = first_impact(t_r, f_r)
        if fi_ref is not None:
            i0 = int(np.searchsorted(t_r, fi_ref.time))
            off = np.flatnonzero(f_r[i0:, fi_ref.side] <= 0.0)
            i1 = i0 + int(off[0]) if off.size else len(t_r)
            fr = refined_peak(f_r[i0:i1, fi_ref.side], t_r[i0:i1])
            out["fi"] = abs(fi - fr) / fr
            out["fi_ref"] = fr
        out["peak_ref"] = pk_ref
    return out


