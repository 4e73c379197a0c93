"""Impedance control of the active RCC (Fig. 11): inner position loop G, sensitivity S, compensator H,
environment E, the stability bounds (8), (11)-(14), and the simulator that runs it on the MuJoCo model.

Conventions (used by every caller)
----------------------------------
* Endpoint coordinates X = (Xt, Xn) [m] are measured from the nominal endpoint (Fig. 8).
* F = (Ft, Fn) [N] is the contact force the tool exerts *on the environment* (the paper's F = E X for
  a spring environment), read by the force sensor between endpoint and tool (Fig. 3).
* The inner loop G (Section V, Fig. 11): one PD law per motor on the resolver angle and the
  tachometer rate, ``tau_i = kp_i (e_qi - q_i) + kd_i (dr_qi/dt - dq_i)``. The rate term uses the
  trajectory r only (backward difference): without it a loop as compliant as Section VI's S cannot
  reach 15 Hz, and applied to the force path it would differentiate the measured force. The joint
  command is the Cartesian
  command mapped through the nominal Jacobian, ``e_q = J0^-1 e`` (J0 is diagonal at the nominal pose,
  Section IV, so each motor serves one direction).
* The compensator (Fig. 11): ``e = r - H F``. H is diagonal (Section VI); its normal entry may be
  low-passed, ``H_n(s) = h_n w_f / (s + w_f)``, the frequency shaping of Fig. 6 (compliant at the robot
  oscillation frequencies, stiff at the burr frequencies).

Linear model per direction (endpoint coordinates; m = I/J^2, b = kd/J^2, k = kp/J^2 from the MuJoCo
M0 and J0 at the nominal pose and the gains). The digital controller samples every T and holds its
output (zero-order hold, mean delay T/2); the force reading is one physics step old (the sensor is
evaluated in the step before). With D(s) = exp(-s T/2):

    G(s)   = (b s + k) D / (m s^2 + (b s + k) D)  position transfer function r -> X (Fig. 12)
    G_H(s) = k D / (m s^2 + (b s + k) D)          the G that multiplies H in (6)-(13) (e - r -> X)
    S(s)   = 1 / (m s^2 + (b s + k) D)            sensitivity (force on the tool -> X), S(0) = J^2/kp
    loop with a spring environment E and constant H:  L(s) = H E G_H(s) exp(-s dt) / (1 + E S(s))

Both G's are ~1 at low frequency (G_H only up to the servo corner); wherever the paper writes G next
to H (eqs. (6)-(14)) this module uses G_H. The force reading passes a first-order low-pass
(``params.force_filter_bandwidth``) and, because the sensor sits between endpoint and tool (Fig. 3),
contains the tool's inertial force m_t a besides the contact force: :func:`force_path` and
:func:`sampled_loop_matrix` include both. Measured against the simulator (tests/test_rcc_control.py):
|G|, |S| and |S + G_H H| agree within 2-3 % up to 15 Hz; the phase lags the model by up to 0.1 rad
at 15 Hz (the sampled loop has about one more period of lag than D(s)).

Stability (Section V). :func:`bound_eq12`, :func:`bound_eq13`, :func:`bound_eq14`, :func:`bound_eq8` are
the paper's conditions on this model; :func:`bound_sampled` is the exact boundary of the simulated
sampled loop (eigenvalues of one control period), which the simulated sweeps reproduce.

The gains follow from the reading of Section VI in ``params.py``: kp_i = J_ii^2 / S_i, kd_i from the
damping ratio. The paper's experiments (Figs. 12-18, the stability sweep) and the claims table built
from them live in :mod:`impedance_envs.rcc.figures`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numba
import numpy as np

from impedance_envs.rcc import model as rcc_model
from impedance_envs.rcc.params import DEFAULT_PARAMS, RccParams

# ---------------------------------------------------------------------------------------------
# Gains and transfer functions
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ServoGains:
    """Inner-loop PD gains and the endpoint-space linear model of both directions (t, n)."""

    kp: tuple[float, float]          # [N m/rad] motors 1, 2
    kd: tuple[float, float]          # [N m s/rad]
    inertia: tuple[float, float]     # diagonal of M0 [kg m^2]
    jacobian: tuple[float, float]    # diagonal of J0 [m/rad]
    period: float                    # controller sampling period T [s]
    force_delay: float               # age of the force reading [s]
    force_filter: float              # corner of the force low-pass [rad/s]
    tool_mass: float                 # mass beyond the force sensor [kg]

    @property
    def mass(self) -> np.ndarray:
        return np.array(self.inertia) / np.array(self.jacobian) ** 2

    @property
    def damping(self) -> np.ndarray:
        return np.array(self.kd) / np.array(self.jacobian) ** 2

    @property
    def stiffness(self) -> np.ndarray:
        """Endpoint servo stiffness 1/S(0) [N/m] (t, n)."""
        return np.array(self.kp) / np.array(self.jacobian) ** 2


def _bandwidth_kd(inertia: float, kp: float, f_bw: float) -> float:
    """kd placing |G(j 2 pi f_bw)| = 1/sqrt(2) for the continuous PD loop, or 0 if unreachable."""
    w = 2 * math.pi * f_bw
    x = (inertia * w * w - kp) ** 2 - 2 * kp * kp
    return math.sqrt(x) / w if (x > 0 and inertia * w * w > kp) else 0.0


def design_gains(p: RccParams = DEFAULT_PARAMS) -> ServoGains:
    """Per-motor PD gains: kp_i = J_ii^2 / S_i (Section VI-A values in the reading ``p.sh_reading``)
    and kd_i = 2 zeta sqrt(kp_i j_i) (``p.servo_damping_ratio``, critical by default), raised to the
    value giving ``p.servo_bandwidth`` when that option is set. With the defaults the G bandwidth is a
    result compared with the paper's 15 Hz (:mod:`impedance_envs.rcc.figures`). M0 and J0 are the
    nominal-pose values of (A1)-(A2), which MuJoCo reproduces (tests/test_rcc_mechanism.py)."""
    J0 = rcc_model.jacobian_a1(rcc_model.NOMINAL_THETA, p)
    M0 = rcc_model.mass_matrix_a2(rcc_model.NOMINAL_THETA, p)
    jac = (float(J0[0, 0]), float(J0[1, 1]))
    inertia = (float(M0[0, 0]), float(M0[1, 1]))
    s = (p.tangential_sensitivity, p.normal_sensitivity)
    kp = tuple(j * j / si for j, si in zip(jac, s, strict=True))
    kd = tuple(2 * p.servo_damping_ratio * math.sqrt(k * i) for k, i in zip(kp, inertia, strict=True))
    if p.servo_bandwidth is not None:
        kd = tuple(max(d, _bandwidth_kd(i, k, p.servo_bandwidth)) for d, k, i in zip(kd, kp, inertia, strict=True))
    return ServoGains(kp=kp, kd=kd, inertia=inertia, jacobian=jac, period=p.control_period,
                      force_delay=p.physics_timestep, force_filter=2 * math.pi * p.force_filter_bandwidth,
                      tool_mass=p.tool_mass)


def force_path(gains: ServoGains, omega) -> np.ndarray:
    """P(j w): force reading -> controller: first-order low-pass and the one-physics-step age."""
    w = np.asarray(omega, dtype=float)
    return gains.force_filter / (1j * w + gains.force_filter) * np.exp(-1j * w * gains.force_delay)


def transfer_functions(gains: ServoGains, omega, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """G(j w) (command r -> X), G_H(j w) (the G multiplying H) and S(j w) of one direction
    (axis 0 = t, 1 = n); the model in the module docstring."""
    s = 1j * np.asarray(omega, dtype=float)
    m, b, k = gains.mass[axis], gains.damping[axis], gains.stiffness[axis]
    D = np.exp(-s * gains.period / 2)
    den = m * s * s + (b * s + k) * D
    return (b * s + k) * D / den, k * D / den, 1.0 / den


def transfer_g_s(gains: ServoGains, omega, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """(G_H, S): the pair that enters (6)-(14)."""
    _, gh, s = transfer_functions(gains, omega, axis)
    return gh, s


def compliance_h(h: float, omega: np.ndarray, corner: float | None = None) -> np.ndarray:
    """H(j w) [m/N]: constant, or h w_f / (j w + w_f) with corner w_f [rad/s]."""
    omega = np.asarray(omega, dtype=float)
    if corner is None or not math.isfinite(corner):
        return np.full(omega.shape, h, dtype=complex)
    return h * corner / (1j * omega + corner)


def endpoint_admittance(gains: ServoGains, omega, axis: int, h: float, corner=None) -> np.ndarray:
    """S + G H (j w) [m/N]: the endpoint admittance of (9) (Fig. 15; ~S + H within the band, (10))."""
    G, S = transfer_g_s(gains, omega, axis)
    return S + G * compliance_h(h, omega, corner) * force_path(gains, omega)


def contact_force_static(gains: ServoGains, axis: int, h: float, x0: float, E: float = math.inf) -> float:
    """Steady contact force [N] when the command lies x0 [m] beyond a spring wall of stiffness E:
    (6) at DC (G = 1, S = J^2/kp), F = x0 / (S + H + 1/E); with E -> inf it is (10), F = (S + H)^-1 x0."""
    return x0 / (1.0 / gains.stiffness[axis] + h + (0.0 if math.isinf(E) else 1.0 / E))


def contact_force_eq10(gains: ServoGains, axis: int, h: float, x0: float) -> float:
    """Static contact force against a rigid wall, (10): F = (S + H)^-1 X0 [N] (S, H at DC)."""
    return contact_force_static(gains, axis, h, x0)


def compensator_for_force(gains: ServoGains, axis: int, x0: float, force: float, E: float = math.inf) -> float:
    """The constant H [m/N] for which :func:`contact_force_static` gives ``force``: the paper's design
    rule "choose H so that (S + H)^-1 is the desired stiffness" (Section VI-B1), solved for H."""
    return x0 / force - 1.0 / gains.stiffness[axis] - (0.0 if math.isinf(E) else 1.0 / E)


def _omega_grid(gains: ServoGains, n: int = 4000) -> np.ndarray:
    return np.geomspace(0.1, math.pi / gains.period, n)  # up to the controller's Nyquist frequency


def bound_eq12(gains: ServoGains, axis: int) -> float:
    """(12): sigma_max(H) <= sigma_min(S) "within the band", rigid environment. As Section VI uses
    it, S is the in-band (flat, DC) value J^2/kp [m/N]."""
    return 1.0 / gains.stiffness[axis]


def bound_eq14(gains: ServoGains, axis: int, E: float) -> float:
    """(14): |H| < |S + 1/E| within the band with G ~ 1, S at its in-band (DC) value [m/N]."""
    return 1.0 / gains.stiffness[axis] + 1.0 / E


def bound_eq13(gains: ServoGains, axis: int, E: float, omega=None) -> float:
    """(13) (the 1-DOF form of (8)): |H G| < |S + 1/E| for all w; the largest constant H allowed
    [m/N]. The force-reading delay is part of the loop, so it multiplies G here."""
    w = _omega_grid(gains) if omega is None else omega
    G, S = transfer_g_s(gains, w, axis)
    return float(np.min(np.abs(S + 1.0 / E) / np.abs(G)))


def bound_eq8(gains: ServoGains, E: tuple[float, float], omega=None) -> float:
    """(8): sigma_max(H) <= 1 / sigma_max(E (S E + I)^-1 G) for all w, diagonal 2x2 matrices [m/N]."""
    w = _omega_grid(gains) if omega is None else omega
    worst = np.zeros_like(w)
    for axis in (0, 1):
        G, S = transfer_g_s(gains, w, axis)
        worst = np.maximum(worst, np.abs(E[axis] * G / (S * E[axis] + 1)))
    return float(1.0 / np.max(worst))


def sampled_loop_matrix(gains: ServoGains, axis: int, E: float, h: float, damping: float = 0.0) -> np.ndarray:
    """One control period of the simulator, linearized about contact with a spring wall, as a
    matrix (one physics step per period, MuJoCo's semi-implicit Euler, the rigid linkage reduced to
    the endpoint mass m of M0 and J0). State z = (x, v, s, y): endpoint penetration, velocity, the
    sensor value of the last step (contact force E x plus the tool's inertial force m_t a) and the
    filtered force reading of the last period. Not in the paper; the independent check of the
    simulator's stability boundary."""
    T = gains.period
    m, b, k = gains.mass[axis], gains.damping[axis], gains.stiffness[axis]
    mt = gains.tool_mass
    a = 1.0 - math.exp(-gains.force_filter * T)
    # y_k = (1-a) y_prev + a s ;  u = k(-h y_k - x) - b v ;  acc = (u - E x)/m
    y = np.array([0.0, 0.0, a, 1.0 - a])
    u = -k * h * y + np.array([-k, -b, 0.0, 0.0])
    acc = (u + np.array([-E, -damping, 0.0, 0.0])) / m
    v1 = np.array([0.0, 1.0, 0.0, 0.0]) + T * acc
    x1 = np.array([1.0, 0.0, 0.0, 0.0]) + T * v1
    s1 = mt * acc + np.array([E, damping, 0.0, 0.0])
    return np.vstack([x1, v1, s1, y])


def sampled_loop_radius(gains: ServoGains, axis: int, E: float, h: float, damping: float = 0.0) -> float:
    """Spectral radius of :func:`sampled_loop_matrix`: the contact loop with constant H (of either
    sign) is stable when it is < 1."""
    return float(np.max(np.abs(np.linalg.eigvals(sampled_loop_matrix(gains, axis, E, h, damping)))))


def bound_sampled(gains: ServoGains, axis: int, E: float, h_hi: float = 1.0, tol: float = 1e-3,
                  damping: float = 0.0) -> float:
    """Largest constant H [m/N] for which :func:`sampled_loop_matrix` has spectral radius < 1
    (bisection; assumes a single stable interval [0, H*], which holds for this loop)."""
    def rho(h: float) -> float:
        return sampled_loop_radius(gains, axis, E, h, damping)

    if rho(0.0) >= 1.0:
        return 0.0
    lo, hi = 0.0, h_hi
    if rho(hi) < 1.0:
        return hi
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if rho(mid) < 1.0 else (lo, mid)
    return lo


# ---------------------------------------------------------------------------------------------
# Environments seen by the tool
# ---------------------------------------------------------------------------------------------

class Environment:
    """Force law of the world on the tool. ``force(x, v, t)`` gets the endpoint position and velocity
    (Xt, Xn) [m, m/s] relative to the nominal endpoint and the time [s]; returns the force ON THE TOOL
    (world x, y) [N]. Called once per physics step, so it may integrate its own state."""

    def reset(self) -> None:
        pass

    def force(self, x: float, y: float, vx: float, vy: float, t: float) -> tuple[float, float]:
        return 0.0, 0.0


class SpringWall(Environment):
    """A stiff flat surface, the E of Fig. 11: a unilateral spring of stiffness E [N/m] (and optional
    damping [N s/m]) whose face is at ``position`` along ``axis`` (0 = Xt, 1 = Xn), the tool pressing
    towards +axis when ``side`` = +1. Figs. 8, 16-17: the edge of a part."""

    def __init__(self, stiffness: float, position: float, axis: int = 1, side: int = 1,
                 damping: float = 0.0):
        if not (math.isfinite(stiffness) and stiffness > 0):
            raise ValueError(f"stiffness must be finite and positive, got {stiffness!r}")
        if axis not in (0, 1) or side not in (-1, 1):
            raise ValueError(f"axis must be 0 or 1 and side +-1, got axis={axis!r}, side={side!r}")
        self.stiffness, self.position, self.axis, self.side, self.damping = stiffness, position, axis, side, damping

    def force(self, x, y, vx, vy, t):
        s = self.side
        pen = s * ((y if self.axis else x) - self.position)
        if pen <= 0.0:
            return 0.0, 0.0
        f = self.stiffness * pen + self.damping * s * (vy if self.axis else vx)
        f = -s * max(f, 0.0)
        return (0.0, f) if self.axis else (f, 0.0)


# ---------------------------------------------------------------------------------------------
# The simulator: MuJoCo linkage + digital controller of Fig. 11
# ---------------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _sensor_world(sens, xmat, f_step):  # pragma: no cover
    """Force sensor reading in the world frame (Xt, Xn), quantized to ``f_step`` (0: not quantized).
    MuJoCo's force sensor gives the force link 2 exerts on the tool in the site frame; quasi-
    statically that is the force the tool exerts on the environment (F of Fig. 11)."""
    f_t = xmat[0] * sens[0] + xmat[1] * sens[1] + xmat[2] * sens[2]
    f_n = xmat[3] * sens[0] + xmat[4] * sens[1] + xmat[5] * sens[2]
    if f_step > 0.0:
        f_t = round(f_t / f_step) * f_step
        f_n = round(f_n / f_step) * f_step
    return f_t, f_n


@numba.njit(cache=True)
def _controller_kernel(qpos, qvel, sens, xmat, st, pr, ctrl, r_t, r_n, h_t, h_n, a_corner):  # pragma: no cover
    """The digital controller of Fig. 11 for one period (the only implementation; RccSim.tick).

    Samples the force sensor (MuJoCo's force sensor of the last step, site frame -> world, quantized
    to ``pr[0]``, first-order low-pass ``pr[1]``), the normal H-path low-pass (``a_corner``), the
    resolvers (quantized to ``pr[2]``) and tachometers; forms e = r - H F, maps it to the motors by the
    diagonal nominal J0 (``pr[3:5]``), and writes the saturated PD torques
    tau_i = kp_i (e_qi - q_i) + kd_i (dr_qi/dt - dq_i) into ``ctrl``. Returns True when saturated.

    pr = [f_step, a_force, q_step, J11, J22, 1/T, kp1, kp2, kd1, kd2, torque_limit]
    st = [F_t reading, F_n reading, F_n after the H low-pass, r_q1 previous, r_q2 previous, started]
    """
    f_t, f_n = _sensor_world(sens, xmat, pr[0])
    st[0] += pr[1] * (f_t - st[0])
    st[1] += pr[1] * (f_n - st[1])
    st[2] += a_corner * (st[1] - st[2])
    q1, q4 = qpos[0], qpos[2]
    if pr[2] > 0.0:
        q1 = round(q1 / pr[2]) * pr[2]
        q4 = round(q4 / pr[2]) * pr[2]
    eq1 = (r_t - h_t * st[0]) / pr[3]          # Fig. 11: e = r - H F, through J0^-1
    eq4 = (r_n - h_n * st[2]) / pr[4]
    rq1, rq4 = r_t / pr[3], r_n / pr[4]
    if st[5] == 0.0:
        st[3], st[4], st[5] = rq1, rq4, 1.0
    de1 = (rq1 - st[3]) * pr[5]
    de4 = (rq4 - st[4]) * pr[5]
    st[3], st[4] = rq1, rq4
    t1 = pr[6] * (eq1 - q1) + pr[8] * (de1 - qvel[0])
    t2 = pr[7] * (eq4 - q4) + pr[9] * (de4 - qvel[2])
    lim = pr[10]
    ctrl[0] = min(max(t1, -lim), lim)
    ctrl[1] = min(max(t2, -lim), lim)
    return abs(t1) > lim or abs(t2) > lim


class RccSim:
    """The linkage in MuJoCo with the digital impedance controller of Fig. 11.

    One :meth:`tick` is one control period: sample the resolvers (quantized), tachometers and force
    sensor (quantized), form ``e = r - H F``, command the PD torques (saturated, zero-order hold),
    then advance ``physics_substeps`` MuJoCo steps, the environment force re-evaluated each step.
    """

    MOTOR_LIMIT = math.radians(25.0)  # beyond this the linkage is far outside Fig. 8: flag divergence

    def __init__(self, params: RccParams = DEFAULT_PARAMS, environment: Environment | None = None,
                 quantize: bool = True, motor_limit: float | None = None):
        """``motor_limit`` [rad]: joint deflection flagged as divergence (default MOTOR_LIMIT); the
        Figs. 16-17 runs deflect the linkage 0.5 in and raise it."""
        self.params = params
        if motor_limit is not None:
            if not (math.isfinite(motor_limit) and 0 < motor_limit < math.pi / 2):
                raise ValueError(f"motor_limit must be in (0, pi/2) rad, got {motor_limit!r}")
            self.MOTOR_LIMIT = motor_limit
        self.gains = design_gains(params)
        self.model = rcc_model.build_model(params)
        self.data = mujoco.MjData(self.model)
        self.environment = environment if environment is not None else Environment()
        self.quantize = quantize
        m = self.model
        self._tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "tool")
        self._site_e = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "endpoint")
        self._site_f = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "force_sensor")
        self._nominal = np.array(rcc_model.endpoint_position(math.pi / 2, math.pi, params))
        self._vel6 = np.zeros(6)
        self._q_step = params.resolver_step
        self._f_step = params.force_resolution
        self._tlim = params.torque_limit
        self._kp, self._kd = self.gains.kp, self.gains.kd
        self._jac = self.gains.jacobian
        self._a_force = 1.0 - math.exp(-2 * math.pi * params.force_filter_bandwidth * params.control_period)
        self._inv_period = 1.0 / params.control_period
        self._dt_phys = params.physics_timestep
        self._inv_dt_phys = 1.0 / params.physics_timestep
        self._n_sub = params.physics_substeps
        self._nominal_xy = (float(self._nominal[0]), float(self._nominal[1]))
        # controller constants and state for _controller_kernel (layouts documented there)
        self._pr = np.array([params.force_resolution if quantize else 0.0, self._a_force,
                             params.resolver_step if quantize else 0.0, self._jac[0], self._jac[1],
                             self._inv_period, self._kp[0], self._kp[1], self._kd[0], self._kd[1],
                             self._tlim], dtype=np.float64)
        self._st = np.zeros(6)
        self._bind_views()
        self.reset()

    def _bind_views(self) -> None:
        d = self.data
        self._qpos, self._qvel, self._ctrl, self._sens = d.qpos, d.qvel, d.ctrl, d.sensordata
        self._xmat_f = d.site_xmat[self._site_f]
        self._xpos_e = d.site_xpos[self._site_e]
        self._xfrc = d.xfrc_applied[self._tool]
        self._warn = tuple(d.warning[int(k)] for k in (mujoco.mjtWarning.mjWARN_BADQPOS,
                                                         mujoco.mjtWarning.mjWARN_BADQVEL,
                                                         mujoco.mjtWarning.mjWARN_BADQACC))

    _VIEWS = ("_qpos", "_qvel", "_ctrl", "_sens", "_xmat_f", "_xpos_e", "_xfrc", "_warn")

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._bind_views()

    # -- state -------------------------------------------------------------------------------
    def reset(self, dtheta=(0.0, 0.0)) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = rcc_model.qpos_from_motors(dtheta[0], dtheta[1], self.params)
        mujoco.mj_forward(self.model, self.data)
        self.environment.reset()
        self._p_prev = self.endpoint()
        self.time = 0.0
        self._st[:] = 0.0
        self._corner_cached = None
        self._a_corner = 1.0
        self.env_force = (0.0, 0.0)
        self.saturated = False
        self.max_closure_violation = 0.0
        self.diverged = False

    def endpoint(self) -> tuple[float, float]:
        """(Xt, Xn) [m] relative to the nominal endpoint."""
        p = self.data.site_xpos[self._site_e]
        return float(p[0] - self._nominal[0]), float(p[1] - self._nominal[1])

    def endpoint_velocity(self) -> tuple[float, float]:
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self._site_e, self._vel6, 0)
        return float(self._vel6[3]), float(self._vel6[4])

    def measured_force(self) -> tuple[float, float]:
        """(Ft, Fn) [N] from the force sensor now: force of the tool on the environment, world frame,
        quantized to the sensor resolution (Section VI: 2.2e-3 lbf) unless ``quantize`` is off."""
        f_t, f_n = _sensor_world(self._sens, self._xmat_f, self._pr[0])
        return float(f_t), float(f_n)

    # -- control period ----------------------------------------------------------------------
    def tick(self, r_t: float, r_n: float, h_t: float, h_n: float, normal_corner: float | None = None) -> None:
        """One control period with command r = (r_t, r_n) [m] and compensator H = diag(h_t, h_n)
        [m/N]; ``normal_corner`` [rad/s] low-passes the normal H path (None: constant H). The
        controller arithmetic is :func:`_controller_kernel`; then the physics steps."""
        if normal_corner is None:
            a_c = 1.0
        else:
            if normal_corner != self._corner_cached:
                self._corner_cached = normal_corner
                self._a_corner = 1.0 - math.exp(-normal_corner * self.params.control_period)
            a_c = self._a_corner
        self.saturated = _controller_kernel(self._qpos, self._qvel, self._sens, self._xmat_f, self._st,
                                            self._pr, self._ctrl, r_t, r_n, h_t, h_n, a_c)
        self.step_physics()

    @property
    def force_reading(self) -> tuple[float, float]:
        """The low-passed force reading (Ft, Fn) [N] the controller used in the last period."""
        return float(self._st[0]), float(self._st[1])

    @property
    def force_filtered_n(self) -> float:
        """The normal force after the H-path low-pass (the F of e_n = r_n - h_n F) [N]."""
        return float(self._st[2])

    @property
    def torque(self) -> tuple[float, float]:
        """Motor torques of the last period [N m] (after saturation)."""
        return float(self._ctrl[0]), float(self._ctrl[1])

    def step_physics(self) -> None:
        """``physics_substeps`` MuJoCo steps; the environment force is evaluated at each step's
        state (endpoint velocity from the change of the endpoint over the last step, which for
        semi-implicit Euler is J0 v at the current velocity up to O(dt))."""
        m, d, force = self.model, self.data, self.environment.force
        dt, inv_dt = self._dt_phys, self._inv_dt_phys
        xfrc, pe = self._xfrc, self._xpos_e
        nx, ny = self._nominal_xy
        x0, y0 = self._p_prev
        fx = fy = 0.0
        for _ in range(self._n_sub):
            mujoco.mj_step1(m, d)
            px, py, _ = pe.tolist()
            x, y = px - nx, py - ny
            fx, fy = force(x, y, (x - x0) * inv_dt, (y - y0) * inv_dt, self.time)
            x0, y0 = x, y
            xfrc[0] = fx
            xfrc[1] = fy
            mujoco.mj_step2(m, d)
            self.time += dt
        self._p_prev = (x0, y0)
        self.env_force = (fx, fy)
        q1, _, q4, _ = self._qpos.tolist()
        v1, _, v4, _ = self._qvel.tolist()
        lim = self.MOTOR_LIMIT
        # MuJoCo resets the data (time -> 0) when it meets a non-finite state: that is divergence too
        if not (abs(q1) < lim and abs(q4) < lim and math.isfinite(v1) and math.isfinite(v4)
                and abs(d.time - self.time) < 1e-6 and self._bad_state_warnings() == 0):
            self.diverged = True

    def _bad_state_warnings(self) -> int:
        a, b, c = self._warn
        return a.number + b.number + c.number

    def closure_violation(self) -> float:
        v = rcc_model.closure_violation(self.model, self.data)
        self.max_closure_violation = max(self.max_closure_violation, v)
        return v
