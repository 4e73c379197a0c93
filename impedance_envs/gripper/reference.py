"""Reference solution of the gripper model with scipy's LSODA (variable order, stiff/non-stiff switching).

Same equations as the compiled integrator -- :func:`impedance_envs.gripper.dynamics.derivative` is the one
source -- but an independent integrator with error control. Tests and the benchmark use it to measure the
accuracy of the fixed-step RK4 default. Continuous model only (no sampled control, no sensor noise).

The listing's current device (Brown 1985, App. B; dynamics module docstring) is a hybrid system: each motor
either tracks its command (slew deficit e = 0) or slews at the voltage limit. The reference integrates it
as such, with located events instead of the fixed-step integrator's per-step projection: a motor in
tracking mode has e held at 0 until the voltage the command needs, ``readout`` O_VREQ, reaches +-Vmax (event
on Vmax - |V_req|); it then slews with the driver voltage held at that sign (``P_SLEWDIR*`` of a copy of the
packed parameters) until e returns to 0 (event on e), where it tracks again. LSODA is restarted at each
event, so no step straddles a switch of the driver.

The ball contacts (App. B "rubber ball force") switch too: each one-sided spring-damper is active while
min(pen, k*pen + p*dpen) > 0 (:func:`impedance_envs.gripper.dynamics._contact_phi`); at touch-down its force
jumps from 0 to p*dpen, at release (the clip) and at pen back to 0 its rate jumps. Those are events as well
(every segment ends at a contact switch and LSODA restarts there). ``event_samples=True`` also samples the
trajectory ``PROBE`` after each contact switch, so that the force just after a touch-down (the largest of a
damped impact, which the regular samples miss) is in the result.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.layout import S
from impedance_envs.gripper.params import Ball, Gains, GripperParams
from impedance_envs.gripper.sim import Reference, Trajectory, reference_samples

#: Most driver switches (tracking <-> slewing) and contact switches one reference run may take.
MAX_SEGMENTS = 100000
#: How far past a segment start [s] the modes and the signs of the switching functions are judged.
PROBE = 1e-9


def simulate_lsoda(duration: float, gains: Gains = Gains(), ball: Ball | None = None,
                   reference: Reference = (0.0, 0.0), params: GripperParams = GripperParams(), *,
                   rtol: float = 1e-7, atol: float | np.ndarray | None = None,
                   sample_interval: float = 1e-5, max_step: float = np.inf,
                   initial_state: np.ndarray | None = None, inputs: tuple | None = None,
                   event_samples: bool = False, interpreted: bool = False) -> Trajectory:
    """Integrate the model with ``scipy.integrate.solve_ivp(method="LSODA")`` and sample it like
    :func:`~impedance_envs.gripper.simulate`. ``atol`` defaults to rtol times a per-state scale (1 cm, 1 m/s,
    their angular equivalents, 1 A).

    initial_state: full 20-state start (default :func:`~impedance_envs.gripper.dynamics.initial_state`, fingers
    open); a nonzero slew deficit starts that motor slewing toward its command. inputs: ``(t, U, G)``
    piecewise-constant commands U (n, 2) [m] and gains G (n, 6), row j held from t[j] to t[j + 1] (t[0] = 0;
    e.g. an environment's applied inputs per agent period, taken as they are: no quantisation); overrides
    ``gains`` and ``reference``. LSODA restarts at each t[j], and the t[j] are added to the sample times.
    event_samples: add a sample ``PROBE`` after each contact switch (module docstring). interpreted: run
    :func:`~impedance_envs.gripper.dynamics.derivative`, ``readout`` and ``_contact_phi`` in the Python interpreter
    (their ``py_func``; the small helpers they call and the readout of the samples stay compiled), the "plain
    scipy" baseline of ``benchmarks.bench_gripper_core``; the same arithmetic, so the same trajectory."""
    if params.control_sample_rate > 0 or params.sensor_noise_rms > 0 or params.dither_amplitude > 0:
        raise ValueError("the LSODA reference covers the continuous, noiseless model only")
    derivative, readout, contact_phi = ((dyn.derivative.py_func, dyn.readout.py_func, dyn._contact_phi.py_func)
                                        if interpreted else (dyn.derivative, dyn.readout, dyn._contact_phi))
    p = dyn.pack_params(params, ball)
    g = gains.quantized(params).to_array()
    x0 = dyn.initial_state(params, ball) if initial_state is None else np.array(initial_state, dtype=float)
    if inputs is not None:
        t_in, u_in, g_in = (np.asarray(v, dtype=float) for v in inputs)
        if t_in.ndim != 1 or t_in[0] != 0.0 or np.any(np.diff(t_in) <= 0) or u_in.shape != (len(t_in), 2) \
                or g_in.shape != (len(t_in), 6):
            raise ValueError("inputs must be (t, U, G) with t increasing from 0, U (n, 2) and G (n, 6)")
        u_cur = u_in[0].copy()
        g[:] = g_in[0]

        def u_at(t):
            return u_cur
    elif callable(reference):
        def u_at(t):
            return reference_samples(reference, np.array([t]), params)[0]
    else:
        u_const = reference_samples(reference, np.zeros(1), params)[0]

        def u_at(t):
            return u_const
    if atol is None:
        rg = params.pinion_radius
        scale = np.array([1e-2, 1.0, 1e-2 / rg, 1.0 / rg] * 2 + [1e-2, 1.0] + [1e-2, 1.0] * 3 + [1.0] * 4)
        atol = rtol * scale
    times = np.arange(0.0, duration + 0.5 * sample_interval, sample_interval)
    times = times[times <= duration]
    if inputs is not None:
        times = np.union1d(times, t_in[t_in <= duration])
    listing = params.current_model == "listing"
    vmax = params.voltage_limit
    # mode per motor: 0 tracking (e held at 0), +-1 slewing with V = +-Vmax (V = +Vmax while e < 0)
    modes = [0 if x0[S.SLEW1 + s] == 0.0 else (1 if x0[S.SLEW1 + s] < 0.0 else -1) for s in range(2)]
    dx = np.empty(dyn.N_STATE)
    out = np.empty(dyn.N_OUT)
    scratch = np.empty(dyn.N_STATE)

    def seg_params():
        q = p.copy()
        q[dyn.P_SLEWDIR1], q[dyn.P_SLEWDIR2] = float(modes[0]), float(modes[1])
        return q

    def make_fun(q):
        def fun(t, x):
            u = u_at(t)
            xx = x.copy()
            for s in range(2):
                if listing and modes[s] == 0:
                    xx[S.SLEW1 + s] = 0.0
            derivative(t, xx, u[0], u[1], 0.0, 0.0, 0.0, 0.0, 0, g, q, dx)
            r = dx.copy()
            for s in range(2):
                if listing and modes[s] == 0:
                    r[S.SLEW1 + s] = 0.0
            return r
        return fun

    imax = params.current_limit
    n_device = 4 if listing else 0
    contacts = ball is not None

    def raw_events(q):
        """Switching functions of the device in the current modes (listing device only) and of the ball
        contacts; each changes sign at a switch. The first ``n_device`` are the device's."""
        fs = []
        if contacts:
            for s in range(2):
                def contact(t, x, s=s):
                    return contact_phi(x, q, s)[0]
                fs.append(contact)
        if not listing:
            return fs
        dev = []
        for s in range(2):
            if modes[s] == 0:
                def margin(t, x, s=s):
                    u = u_at(t)
                    xx = x.copy()
                    xx[S.SLEW1 + s] = 0.0
                    readout(t, xx, u[0], u[1], 0.0, 0.0, 0.0, 0.0, 0, g, q, scratch, out)
                    return vmax - abs(out[dyn.O_VREQ1 + s])
            else:
                def margin(t, x, s=s):
                    return x[S.SLEW1 + s]
            dev.append(margin)

            # the +-Imax clip of the command makes dIc/dt (and V_req) jump: a segment ends there too
            def clip(t, x, s=s):
                return abs(x[S.CMD1 + s]) - imax
            dev.append(clip)
        return dev + fs

    def make_events(q, t_start, x_start):
        """Terminal events; at the start of a segment (where a switching function may be exactly 0) each
        reports the sign it takes just after, so that the switch that began the segment is not found again."""
        f0 = make_fun(q)(t_start, x_start)
        probe = x_start + PROBE * f0
        events = []
        for fn in raw_events(q):
            s0 = fn(t_start + PROBE, probe)
            s0 = 1.0 if s0 >= 0 else -1.0

            def ev(t, x, fn=fn, s0=s0):
                return s0 if t <= t_start + PROBE else fn(t, x)
            ev.terminal = True
            events.append(ev)
        return events

    def track_or_slew(t, x):
        """Modes at a segment start, judged just after it (two switches may fall within rounding of each
        other, and the integrator stops at the first): a slewing motor whose deficit is 0 or about to change
        sign has caught up; a tracking motor whose command needs more than Vmax slews."""
        q = seg_params()
        f0 = make_fun(q)(t, x)
        for s in range(2):
            i = S.SLEW1 + s
            # slewing with V = +Vmax means e < 0: e >= 0 now or just after is a catch-up
            if modes[s] != 0 and (x[i] * modes[s] >= 0.0 or (x[i] + PROBE * f0[i]) * modes[s] >= 0.0):
                x[i] = 0.0
                modes[s] = 0
        q = seg_params()
        probe = x + PROBE * make_fun(q)(t, x)
        for s in range(2):
            if modes[s] == 0:
                probe[S.SLEW1 + s] = 0.0
                u = u_at(t + PROBE)
                readout(t + PROBE, probe, u[0], u[1], 0.0, 0.0, 0.0, 0.0, 0, g, q, scratch, out)
                if abs(out[dyn.O_VREQ1 + s]) > vmax:
                    modes[s] = 1 if out[dyn.O_VREQ1 + s] > 0 else -1

    t0, x = 0.0, x0.copy()
    after_contact = False
    seg_t, seg_x, seg_q, seg_ug = [], [], [], []
    nfev = 0
    for _ in range(MAX_SEGMENTS):
        t_end = duration
        if inputs is not None:
            j = int(np.searchsorted(t_in, t0, side="right")) - 1
            u_cur[:] = u_in[j]
            g[:] = g_in[j]
            if j + 1 < len(t_in) and t_in[j + 1] < duration:
                t_end = float(t_in[j + 1])
        if listing:
            track_or_slew(t0, x)
        q = seg_params()
        sel = times[((times >= t0) if t0 == 0.0 else (times > t0)) & (times <= t_end)]
        if after_contact and t0 + PROBE < t_end:
            sel = np.union1d(sel, [t0 + PROBE])
        after_contact = False
        sol = solve_ivp(make_fun(q), (t0, t_end), x, method="LSODA", t_eval=sel, rtol=rtol, atol=atol,
                        max_step=max_step, events=make_events(q, t0, x) if (listing or contacts) else None)
        if not sol.success:
            raise RuntimeError(f"LSODA failed: {sol.message}")
        nfev += int(sol.nfev)
        if len(sol.t):
            seg_t.append(sol.t)
            seg_x.append(np.asarray(sol.y).T.copy())
            seg_q.append(np.repeat(q[None], len(sol.t), axis=0))
            seg_ug.append(np.repeat(np.r_[u_at(t0), g][None], len(sol.t), axis=0))
        if sol.status != 1:
            if t_end >= duration:
                break
            # end of a piece of the inputs: restart there with the next one
            t0, x = t_end, np.asarray(sol.y)[:, -1].copy()
            continue
        hit = [i for i in range(len(sol.t_events)) if len(sol.t_events[i])]
        t0 = float(sol.t_events[hit[0]][0])
        x = sol.y_events[hit[0]][0].copy()
        after_contact = event_samples and any(i >= n_device for i in hit)
        for i in hit:
            if i >= n_device:
                # a ball contact switched: the restart is all it takes (the force follows the state)
                continue
            s = i // 2
            if i % 2 == 0 and modes[s] != 0:
                # caught up with the command: track it again
                x[S.SLEW1 + s] = 0.0
                modes[s] = 0
            elif i % 2 == 0:
                # the command needs the voltage limit: slew at +-Vmax
                u = u_at(t0)
                readout(t0, x, u[0], u[1], 0.0, 0.0, 0.0, 0.0, 0, g, q, scratch, out)
                modes[s] = 1 if out[dyn.O_VREQ1 + s] > 0 else -1
        if t0 >= duration:
            break
    else:
        raise RuntimeError(f"LSODA reference: more than {MAX_SEGMENTS} driver or contact switches")
    t_all = np.concatenate(seg_t)
    states = np.concatenate(seg_x)
    q_all = np.concatenate(seg_q)
    ug_all = np.concatenate(seg_ug)
    outs = np.empty((len(t_all), dyn.N_OUT))
    u_rec = np.empty((len(t_all), 2))
    for i, (t, xs, q, ug) in enumerate(zip(t_all, states, q_all, ug_all, strict=False)):
        u = ug[:2] if inputs is not None else u_at(t)
        u_rec[i] = u
        dyn.readout(t, xs, u[0], u[1], 0.0, 0.0, 0.0, 0.0, 0, ug[2:], q, scratch, outs[i])  # compiled: not integration
    return Trajectory(time=t_all, state=states, outputs=outs, reference=u_rec, params=params, ball=ball,
                      steps=nfev)
