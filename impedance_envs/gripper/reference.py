"""Reference solution of the gripper model with scipy's LSODA (variable order, stiff/non-stiff switching).

Same equations as the compiled integrator -- :func:`impedance_envs.gripper.dynamics.derivative` is the one
source -- but an independent integrator with error control. Tests and the benchmark use it to measure the
accuracy of the fixed-step RK4 default. Continuous model only (no sampled control, no sensor noise).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.params import Ball, Gains, GripperParams
from impedance_envs.gripper.simulate import Reference, Trajectory, reference_samples


def simulate_lsoda(duration: float, gains: Gains = Gains(), ball: Ball | None = None,
                   reference: Reference = (0.0, 0.0), params: GripperParams = GripperParams(), *,
                   rtol: float = 1e-7, atol: float | np.ndarray | None = None,
                   sample_interval: float = 1e-5, max_step: float = np.inf) -> Trajectory:
    """Integrate the model with ``scipy.integrate.solve_ivp(method="LSODA")`` and sample it like
    :func:`~impedance_envs.gripper.simulate`. ``atol`` defaults to rtol times a per-state scale (1 cm, 1 m/s,
    their angular equivalents, 1 A)."""
    if params.control_sample_rate > 0 or params.sensor_noise_rms > 0 or params.dither_amplitude > 0:
        raise ValueError("the LSODA reference covers the continuous, noiseless model only")
    p = dyn.pack_params(params, ball)
    g = gains.quantized(params).to_array()
    x0 = dyn.initial_state(params, ball)
    if callable(reference):
        def u_at(t):
            return reference_samples(reference, np.array([t]), params)[0]
    else:
        u_const = reference_samples(reference, np.zeros(1), params)[0]

        def u_at(t):
            return u_const
    dx = np.empty(dyn.N_STATE)

    def fun(t, x):
        u = u_at(t)
        dyn.derivative(t, x, u[0], u[1], 0.0, 0.0, 0.0, 0.0, 0, g, p, dx)
        return dx.copy()

    if atol is None:
        rg = params.pinion_radius
        scale = np.array([1e-2, 1.0, 1e-2 / rg, 1.0 / rg] * 2 + [1e-2, 1.0] + [1e-2, 1.0] * 3 + [1.0] * 4)
        atol = rtol * scale
    times = np.arange(0.0, duration + 0.5 * sample_interval, sample_interval)
    times = times[times <= duration]
    sol = solve_ivp(fun, (0.0, duration), x0, method="LSODA", t_eval=times, rtol=rtol, atol=atol,
                    max_step=max_step)
    if not sol.success:
        raise RuntimeError(f"LSODA failed: {sol.message}")
    states = sol.y.T.copy()
    outs = np.empty((len(sol.t), dyn.N_OUT))
    scratch = np.empty(dyn.N_STATE)
    u_rec = np.empty((len(sol.t), 2))
    for i, (t, x) in enumerate(zip(sol.t, states)):
        u = u_at(t)
        u_rec[i] = u
        dyn.readout(t, x, u[0], u[1], 0.0, 0.0, 0.0, 0.0, 0, g, p, scratch, outs[i])
    traj = Trajectory(time=sol.t.copy(), state=states, outputs=outs, reference=u_rec, params=params, ball=ball,
                      steps=int(sol.nfev))
    return traj
