"""``simulate``: one run of the gripper model from fully open, returning a :class:`Trajectory`.

The physics is :mod:`impedance_envs.gripper.dynamics`; this module turns the public arguments (gains,
ball, reference, parameters) into the kernel's inputs and the recorded arrays into named fields.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from collections.abc import Callable

import numpy as np

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.control import Measurement, Supervisor
from impedance_envs.gripper.layout import S
from impedance_envs.gripper.params import Ball, Gains, GripperParams

Reference = tuple | Callable[[float], tuple]
GainSchedule = Gains | Callable[[float], Gains]

#: Default RK4 step [s]. The fastest poles of the default model are the RC differentiators and the current
#: loop (1/10 us + Ra/La = 1.02e5 1/s); RK4's real-axis stability limit is 2.785/|lambda| = 27 us. 5 us is
#: what the paper's whole parameter range needs: at 10 us the Fig. 5 runs already agree with LSODA (rtol 1e-9)
#: to 0.009 % on peak forces, but a very damped ball (Fig. 6b, p3 = 1e3-1e4 N s/m) makes the contact force jump
#: at touch-down and its first-impact ratio is off by 27 % at 10 us, converged (0.8645 +- 1e-4) at 5, 2.5 and
#: 1.25 us. At 5 us the Fig. 5 peaks agree with LSODA to 0.011 %, the final positions to 0.35 um
#: (tests/test_gripper_core.py, benchmarks/bench_gripper_core.py).
DEFAULT_STEP = 5e-6
#: Gains callables are sampled at this interval (10 kHz), references every step.
GAIN_SAMPLE_INTERVAL = 1e-4
MAX_SAMPLE_INTERVAL = 2e-5


class SimulationDiverged(RuntimeError):
    """The state left the physical range (|x| > 1e6 or NaN): the run is not returned as NaN."""


@dataclass
class Trajectory:
    """A recorded run. Arrays share the first axis (samples, at most 20 us apart).

    time (n,) s; finger_position (n, 2) m (left, right); finger_velocity (n, 2) m/s; ball_position (n,) m;
    ball_velocity (n,) m/s; contact_force (n, 2) N >= 0 (left finger on ball, right finger on ball);
    motor_current (n, 2) A (armature); motor_voltage (n, 2) V; motor_angle (n, 2) rad; current_command
    (n, 2) A (driver-pole state, before the +-Imax clip); gear_force (n, 2) N; finger_acceleration (n, 2) m/s^2 (true);
    velocity_estimate, acceleration_estimate (n, 2): the RC differentiator outputs; reference (n, 2) m;
    state (n, 20). ``diverged`` is True if the run was stopped early (only with ``on_divergence="flag"``).
    """

    time: np.ndarray
    state: np.ndarray
    outputs: np.ndarray
    reference: np.ndarray
    params: GripperParams
    ball: Ball | None
    diverged: bool = False
    gear_face_switches: np.ndarray = field(default_factory=lambda: np.zeros(2))
    #: the integrator's bookkeeping vector at the end (layout ``dynamics.A_*``: counters, first impact, ...)
    aux: np.ndarray = field(default_factory=lambda: np.zeros(dyn.N_AUX))
    steps: int = 0
    rejected_steps: int = 0

    @property
    def finger_position(self) -> np.ndarray:
        return self.state[:, [S.X1, S.X2]]

    @property
    def finger_velocity(self) -> np.ndarray:
        return self.state[:, [S.V1, S.V2]]

    @property
    def motor_angle(self) -> np.ndarray:
        return self.state[:, [S.TH1, S.TH2]]

    @property
    def ball_position(self) -> np.ndarray:
        return self.state[:, S.XB]

    @property
    def ball_velocity(self) -> np.ndarray:
        return self.state[:, S.VB]

    @property
    def current_command(self) -> np.ndarray:
        return self.state[:, [S.CMD1, S.CMD2]]

    @property
    def motor_current(self) -> np.ndarray:
        return self.outputs[:, [dyn.O_IA1, dyn.O_IA2]]

    @property
    def contact_force(self) -> np.ndarray:
        return self.outputs[:, [dyn.O_FL, dyn.O_FR]]

    @property
    def motor_voltage(self) -> np.ndarray:
        return self.outputs[:, [dyn.O_V1, dyn.O_V2]]

    @property
    def gear_force(self) -> np.ndarray:
        return self.outputs[:, [dyn.O_GEAR1, dyn.O_GEAR2]]

    @property
    def finger_acceleration(self) -> np.ndarray:
        return self.outputs[:, [dyn.O_ACC1, dyn.O_ACC2]]

    @property
    def velocity_estimate(self) -> np.ndarray:
        return self.outputs[:, [dyn.O_VEST1, dyn.O_VEST2]]

    @property
    def acceleration_estimate(self) -> np.ndarray:
        return self.outputs[:, [dyn.O_AEST1, dyn.O_AEST2]]


def _check_number(name: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number, got {v!r}")
    return float(v)


def reference_samples(reference: Reference, times: np.ndarray, params: GripperParams) -> np.ndarray:
    """(len(times), 2) position commands: a constant pair stepped at t = 0, or a callable t -> (u1, u2);
    rounded to the command DACs when ``params.command_bits`` > 0."""
    if callable(reference):
        u = np.array([reference(float(t)) for t in times], dtype=np.float64)
        if u.shape != (len(times), 2):
            raise ValueError(f"reference(t) must return a pair (u1, u2), got shape {u.shape[1:]}")
    else:
        try:
            u1, u2 = reference
        except (TypeError, ValueError):
            raise ValueError(f"reference must be a pair (u1, u2) or a callable, got {reference!r}") from None
        u = np.empty((len(times), 2))
        u[:, 0] = _check_number("reference[0]", u1)
        u[:, 1] = _check_number("reference[1]", u2)
    if not np.all(np.isfinite(u)):
        raise ValueError("reference must be finite")
    return np.asarray(params.quantize_command(u), dtype=np.float64)


def sensor_noise(params: GripperParams, n_steps: int, step: float, rng: np.random.Generator) -> np.ndarray:
    """Per-step position-sensor noise (n_steps, 2): white samples of RMS ``params.sensor_noise_rms`` held for
    ``params.sensor_noise_hold``; shape (0, 2) when the sensor is noiseless."""
    sigma = params.sensor_noise_rms
    if sigma == 0.0:
        return np.zeros((0, 2))
    hold = dyn.noise_hold_steps(params, step)
    n_samples = -(-n_steps // hold)
    samples = rng.normal(0.0, sigma, size=(n_samples, 2))
    return np.repeat(samples, hold, axis=0)[:n_steps]


def simulate(duration: float, gains: GainSchedule = Gains(), ball: Ball | None = None,
             reference: Reference = (0.0, 0.0), params: GripperParams = GripperParams(), *,
             step: float | None = None, sample_interval: float = MAX_SAMPLE_INTERVAL,
             integrator: str = "rk4", initial: tuple[float, float] | None = None,
             seed: int | None = None, on_divergence: str = "raise",
             adaptive_alpha: float = 1.0, adaptive_bound: float = 1e-14,
             supervisor: Supervisor | None = None) -> Trajectory:
    """Simulate the gripper closing from fully open (Brown 1985, Sec. IV set-up) for ``duration`` seconds.

    gains: :class:`Gains`, or a callable t -> Gains (sampled every 100 us; the "move finger" schedule).
    ball: the object, or None. reference: (u1, u2) stepped at t = 0, or a callable t -> (u1, u2) (sampled
    every integration step). params: :class:`GripperParams`. step: RK4 step (default 5 us). integrator:
    "rk4" (compiled fixed step) or "adaptive" (App. A step-size rule, eq. (36), ``adaptive_alpha``,
    ``adaptive_bound``; continuous models only). initial: start positions (left, right), default fully open.
    supervisor: a :class:`~impedance_envs.gripper.control.Supervisor` called every ``supervisor.period`` with
    the measurement, returning commands and gains (overrides ``gains`` and ``reference``; e.g. CloseToForce).
    seed: sensor-noise seed. on_divergence: "raise" (SimulationDiverged) or "flag" (trajectory truncated,
    ``diverged=True``). Gains are rounded to the MDAC grid when ``params.gain_bits`` > 0.
    """
    duration = _check_number("duration", duration)
    if duration <= 0:
        raise ValueError(f"duration must be > 0, got {duration!r}")
    if not isinstance(params, GripperParams):
        raise ValueError(f"params must be a GripperParams, got {type(params).__name__}")
    if ball is not None and not isinstance(ball, Ball):
        raise ValueError(f"ball must be a Ball or None, got {type(ball).__name__}")
    if not (isinstance(gains, Gains) or callable(gains)):
        raise ValueError(f"gains must be Gains or a callable t -> Gains, got {type(gains).__name__}")
    if on_divergence not in ("raise", "flag"):
        raise ValueError(f"on_divergence must be 'raise' or 'flag', got {on_divergence!r}")
    h = DEFAULT_STEP if step is None else _check_number("step", step)
    if h <= 0:
        raise ValueError(f"step must be > 0, got {step!r}")
    sample_interval = _check_number("sample_interval", sample_interval)
    if not 0 < sample_interval <= MAX_SAMPLE_INTERVAL:
        raise ValueError(f"sample_interval must be in (0, {MAX_SAMPLE_INTERVAL}], got {sample_interval!r}")

    p = dyn.pack_params(params, ball)
    x = dyn.initial_state(params, ball, *(initial or (-0.03175, 0.03175)))
    aux = dyn.new_aux()

    def gains_at(t: float) -> np.ndarray:
        gg = gains(t) if callable(gains) else gains
        if not isinstance(gg, Gains):
            raise ValueError(f"gains(t) must return Gains, got {type(gg).__name__}")
        return gg.quantized(params).to_array()

    if supervisor is not None and not isinstance(supervisor, Supervisor):
        raise ValueError(f"supervisor must be a Supervisor, got {type(supervisor).__name__}")
    if integrator == "adaptive":
        if supervisor is not None or callable(gains):
            raise ValueError("integrator='adaptive' takes constant gains and no supervisor")
        return _simulate_adaptive(duration, gains_at, ball, reference, params, p, x, aux, h, on_divergence,
                                  adaptive_alpha, adaptive_bound)
    if integrator != "rk4":
        raise ValueError(f"integrator must be 'rk4' or 'adaptive', got {integrator!r}")

    n_steps = int(math.ceil(duration / h - 1e-9))
    rec_every = max(1, int(math.floor(sample_interval / h + 1e-9)))
    noise = sensor_noise(params, n_steps, h, np.random.default_rng(seed))
    hold = dyn.hold_steps_for(params, h)
    if supervisor is not None:
        chunk = dyn.steps_per_period(supervisor.period, h, "supervisor.period", "step")
        u = np.empty((n_steps, 2))
    else:
        u = reference_samples(reference, np.arange(n_steps) * h, params)
        chunk = n_steps if not callable(gains) else max(1, int(round(GAIN_SAMPLE_INTERVAL / h)))
    n_rec = -(-n_steps // rec_every) + 1 + -(-n_steps // chunk)
    rec_x = np.empty((n_rec, dyn.N_STATE))
    rec_o = np.empty((n_rec, dyn.N_OUT))
    rec_k = np.empty(n_rec, dtype=np.int64)  # step index of each record
    j = 0
    k0 = 0
    diverged = False
    g = gains_at(0.0) if supervisor is None else None
    while k0 < n_steps:
        n = min(chunk, n_steps - k0)
        if supervisor is not None:
            m = measure(x, noise[k0] if noise.shape[0] else (0.0, 0.0), k0 * h, params)
            if k0 == 0:
                supervisor.reset(m)
            (u1, u2), gg = supervisor(m)
            g = gg.quantized(params).to_array()
            u[k0:k0 + n] = params.quantize_command(np.array([u1, u2]))
        elif callable(gains):
            g = gains_at(k0 * h)
        # records fall on the global grid k % rec_every == 0
        first = (-k0) % rec_every
        nr = 0 if first >= n else -(-(n - first) // rec_every)
        taken = dyn.advance(x, h, n, u[k0:k0 + n], noise[k0:k0 + n] if noise.shape[0] else noise, g, p, hold,
                            aux, rec_every, rec_x[j:j + nr], rec_o[j:j + nr], first)
        done = min(taken, n)
        nw = 0 if first >= done else -(-(done - first) // rec_every)
        rec_k[j:j + nw] = k0 + first + rec_every * np.arange(nw)
        j += nw
        k0 += taken
        if taken < n:
            diverged = True
            break
    if diverged:
        if on_divergence == "raise":
            raise SimulationDiverged(f"gripper simulation diverged at t = {aux[dyn.A_TIME]:.6g} s "
                                     f"(gains {np.asarray(g).tolist()}, step {h} s)")
    else:
        rec_x[j] = x
        dyn.readout(aux[dyn.A_TIME], x, u[-1, 0], u[-1, 1], 0.0, 0.0, aux[dyn.A_HOLD1], aux[dyn.A_HOLD2],
                    1 if hold else 0, g, p, np.empty(dyn.N_STATE), rec_o[j])
        rec_k[j] = n_steps
        j += 1
    t_rec = rec_k[:j] * h
    return Trajectory(time=t_rec, state=rec_x[:j].copy(), outputs=rec_o[:j].copy(),
                      reference=u[np.minimum(rec_k[:j], n_steps - 1)], params=params, ball=ball,
                      diverged=diverged, gear_face_switches=aux[[dyn.A_SW1, dyn.A_SW2]].copy(), aux=aux.copy(),
                      steps=k0)


def measure(x: np.ndarray, noise, t: float, params: GripperParams) -> Measurement:
    """What the hardware senses at state ``x``: positions with sensor noise, the RC velocity estimates
    (App. B dy[10], dy[12]) and the armature currents."""
    y = np.array([x[S.X1] + noise[0], x[S.X2] + noise[1]])
    vel = (y - x[[S.RC_V1, S.RC_V2]]) / params.differentiator_tau
    return Measurement(t=t, position=y, velocity=vel,
                       current=np.array(dyn.armature_currents(x, params.current_limit)))


def _simulate_adaptive(duration, gains_at, ball, reference, params, p, x, aux, h0, on_divergence, alpha, bound):
    if params.control_sample_rate > 0 or params.sensor_noise_rms > 0:
        raise ValueError("integrator='adaptive' supports the continuous model only "
                         "(control_sample_rate = 0, sensor_snr_db = inf)")
    if not callable(gains_at) or alpha <= 0 or bound <= 0:
        raise ValueError("adaptive_alpha and adaptive_bound must be > 0")
    u_dt = 1e-5
    grid = np.arange(int(math.ceil(duration / u_dt)) + 1) * u_dt
    u = reference_samples(reference, grid, params)
    g = gains_at(0.0)
    # per-state scales for the figure of merit: 1 cm, 1 m/s, 1 cm/rg, 1 m/s/rg, ..., 1 A
    rg = params.pinion_radius
    scale = np.array([1e-2, 1.0, 1e-2 / rg, 1.0 / rg] * 2 + [1e-2, 1.0] + [1e-2, 1.0] * 3 + [1.0] * 4)
    h_max = MAX_SAMPLE_INTERVAL
    blocks_x, blocks_o, blocks_t = [], [], []
    steps = rejected = 0
    h = min(h0, h_max)
    while aux[dyn.A_TIME] < duration - 1e-15 and aux[dyn.A_DIV] == 0:
        rec_x = np.empty((20000, dyn.N_STATE))
        rec_o = np.empty((20000, dyn.N_OUT))
        rec_t = np.empty(20000)
        j, s, r, h = dyn.advance_adaptive(x, duration, h, 1e-9, h_max, alpha, bound, scale, u, u_dt, g, p, aux,
                                          rec_x, rec_o, rec_t)
        steps += s
        rejected += r
        blocks_x.append(rec_x[:j])
        blocks_o.append(rec_o[:j])
        blocks_t.append(rec_t[:j])
    rec_x = np.concatenate(blocks_x + [np.empty((1, dyn.N_STATE))])
    rec_o = np.concatenate(blocks_o + [np.empty((1, dyn.N_OUT))])
    rec_t = np.concatenate(blocks_t + [np.empty(1)])
    j = len(rec_t) - 1
    diverged = aux[dyn.A_DIV] > 0
    if diverged and on_divergence == "raise":
        raise SimulationDiverged(f"gripper simulation diverged at t = {aux[dyn.A_TIME]:.6g} s")
    if not diverged:
        rec_x[j] = x
        dyn.readout(aux[dyn.A_TIME], x, u[-1, 0], u[-1, 1], 0.0, 0.0, 0.0, 0.0, 0, g, p, np.empty(dyn.N_STATE),
                    rec_o[j])
        rec_t[j] = aux[dyn.A_TIME]
        j += 1
    idx = np.minimum((rec_t[:j] / u_dt + 1e-9).astype(np.int64), len(u) - 1)
    return Trajectory(time=rec_t[:j].copy(), state=rec_x[:j].copy(), outputs=rec_o[:j].copy(), reference=u[idx],
                      params=params, ball=ball, diverged=diverged,
                      gear_face_switches=aux[[dyn.A_SW1, dyn.A_SW2]].copy(), aux=aux.copy(), steps=steps,
                      rejected_steps=rejected)
