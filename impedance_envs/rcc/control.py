"""Impedance control of the active RCC (Fig. 11): inner position loop G, sensitivity S, compensator H,
environment E, the servo design and the stability bounds (8), (11)-(14). The simulator that runs the
controller on the MuJoCo model is :class:`~impedance_envs.rcc.sim.RccSim`.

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


_MOVED_TO_SIM = ("Environment", "SpringWall", "RccSim")


def __getattr__(name: str):
    """``control.RccSim``, ``control.SpringWall`` and ``control.Environment``: the simulator's earlier
    import path, kept for scripts that use it; the classes live in :mod:`impedance_envs.rcc.sim`
    (imported lazily, as that module imports this one)."""
    if name in _MOVED_TO_SIM:
        from impedance_envs.rcc import sim
        return getattr(sim, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
