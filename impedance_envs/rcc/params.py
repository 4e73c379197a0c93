"""Parameters of the active RCC (H. Kazerooni, IEEE J. Robotics Automat. 4(3), 1988).

One frozen record, SI units. Every field's docstring gives the paper's symbol, section and equation
where the value comes from; values the paper does not give are marked *assumption* with the reason.
Inches and pounds appear only where the paper is quoted, through the constants below.

Reading of Section VI (stated once, used everywhere)
----------------------------------------------------
Section VI prints S = 0.7 (normal) and 0.197 (tangential) in/lbf, H = 0.01 (normal) and 0.194
(tangential) in/lbf, and S + H = 0.39 (normal) and 0.7 (tangential) in/lbf. These cannot all hold:
0.7 + 0.01 != 0.39. We read the S + H sentence as printed and swap the direction labels of the S and
H sentences:

========== ================== ================== ==================== =================
direction  S [in/lbf]         H [in/lbf]         S + H [in/lbf]       K = 1/(S+H)
========== ================== ================== ==================== =================
normal     0.197              0.194              0.391                2.56 lbf/in
tangential 0.7                0.01               0.71                 1.41 lbf/in
========== ================== ================== ==================== =================

Reasons: (i) it is the only pairing that reproduces the printed S + H in both directions; (ii) 0.194
just below 0.197 is H chosen at the rigid-wall bound (12), H <= S, in the same direction; (iii) it
makes the normal direction the stiffer one, which Section III asks for; (iv) the Figs. 16-17
controller (Kn = 4.0, Kt = 0.32 lbf/in) then needs H_n = 1/4.0 - 0.197 = 0.053 and
H_t = 1/0.32 - 0.7 = 2.43 in/lbf, both positive. The other consistent pairing (S as printed) would
need H_n = 0.25 - 0.7 < 0 for Fig. 16, and a negative constant H is unstable against a stiff wall
(closed-loop damping b(1 + H E) < 0 once H < -1/E). Noted against our reading: with equal joint gains
the ratio S_n/S_t = (J22/J11)^2 = 3.6 would match 0.7/0.197 = 3.55 as printed; we use per-motor gains.

Motor model: a linear torque constant from the continuous-stall point (5 lbf-in at 2.25 A,
0.251 N m/A); the commanded current is limited by the 7.5 A amplifier, which caps the torque at
1.88 N m, below the 20 lbf-in peak rating. The peak point (20 lbf-in at 6.7 A, 0.337 N m/A) does not
share that constant (Section VI) and is not modelled; the cap is conservative.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

#: One inch in metres and one pound-force in newtons (exact definitions); used only to quote the paper.
INCH = 0.0254
LBF = 4.4482216152605
LB = 0.45359237
#: Compliance in/lbf -> m/N and stiffness lbf/in -> N/m.
IN_PER_LBF = INCH / LBF
LBF_PER_IN = LBF / INCH
LBF_IN = LBF * INCH  # torque lbf*in -> N*m


def watt_l5(l1: float, l2: float, l3: float) -> float:
    """Endpoint distance l5 from Watt's straight-line condition, eq. (4): l5 - l2 = l1 l5 / l3."""
    return l2 * l3 / (l3 - l1)


@dataclass(frozen=True)
class RccParams:
    """Active RCC parameters (SI). Defaults are the paper's device; see the module docstring."""

    # --- geometry, Section IV, Fig. 8 and Fig. 19 -------------------------------------------------
    crank1_length: float = 0.906 * INCH
    """l1 [m]: crank on motor 1 (Section IV: l1 = 0.906 in)."""
    coupler2_length: float = 1.917 * INCH
    """l2 [m]: coupler from the link-1 joint to the link-3 joint (Section IV: 1.917 in)."""
    coupler3_length: float = 1.917 * INCH
    """l3 [m]: coupler from the link-4 tip to the link-2 joint (Section IV: 1.917 in)."""
    crank4_length: float = 0.906 * INCH
    """l4 [m]: crank on motor 2 (Section IV: 0.906 in)."""
    endpoint_length: float | None = None
    """l5 [m]: endpoint on link 2 measured from the link-1 joint; None -> eq. (4) (3.635 in)."""

    # --- masses, Section II ----------------------------------------------------------------------
    links_mass: float = 0.1114
    """Mass of the links with bearings and force sensor [kg] (Section II: 111.4 g). Split over the
    four links in proportion to their length, each a uniform rod (*assumption*: no mass breakdown)."""
    tool_mass: float = 0.3 * LB
    """Grinding tool mass [kg] at the endpoint (Section II: 0.3 lb)."""
    rotor_inertia: float = 2.0e-5
    """Rotor inertia of each direct-drive motor [kg m^2], part of j1 and j4 in (A2). *Assumption*:
    not given; typical of frameless brushless motors of 0.56 N m continuous torque."""

    # --- actuators and sensors, Section VI -------------------------------------------------------
    stall_torque: float = 5.0 * LBF_IN
    """Continuous stall torque [N m] (Section VI: 5 lbf-in at 2.25 A)."""
    stall_current: float = 2.25
    """Current at the continuous stall torque [A] (Section VI)."""
    peak_torque: float = 20.0 * LBF_IN
    """Peak torque rating [N m] (Section VI: 20 lbf-in at 6.7 A); see the module docstring."""
    amplifier_current_limit: float = 7.5
    """PWM amplifier continuous output current [A] (Section VI)."""
    resolver_bits: int = 12
    """Resolver resolution [bits] (Sections II, VI: 12-bit orientation data)."""
    force_resolution: float = 2.2e-3 * LBF
    """Force sensor resolution [N] (Section VI: 2.2e-3 lbf)."""

    # --- inner position loop G and sensitivity S, Sections V-VI -------------------------------------
    normal_sensitivity: float = 0.197 * IN_PER_LBF
    """S_n [m/N]: DC endpoint compliance of the position loop along Xn (Section VI-A, our reading).
    Sets motor 2's proportional gain kp2 = J22^2 / S_n."""
    tangential_sensitivity: float = 0.7 * IN_PER_LBF
    """S_t [m/N]: DC endpoint compliance along Xt (Section VI-A, our reading); kp1 = J11^2 / S_t."""
    servo_bandwidth: float = 15.0
    """Target -3 dB bandwidth of G per motor [Hz] (Abstract, Section II: 15 Hz). Derivative gain:
    the larger of critical damping and the value placing |G| at -3 dB at this frequency."""
    force_filter_bandwidth: float = 100.0
    """Corner of the first-order low-pass on the force reading [Hz] (charge amplifier and anti-alias
    filter). *Assumption*: not given. The sensor sits between endpoint and tool (Fig. 3), so it also
    reads the tool's inertial force m_t a; unfiltered, that closes an algebraic loop through H which
    goes unstable at the sampling frequency once k H m_t / m > 1 (k, m: servo stiffness and mass)."""
    control_period: float = 1.0e-3
    """Sampling period of the digital controller [s] (*assumption*: not given; 1 kHz)."""
    physics_substeps: int = 1
    """MuJoCo steps per control period; the environment force is re-evaluated every physics step."""

    # --- loop closure ----------------------------------------------------------------------------
    closure_timeconst: float = 2.0e-3
    """solref time constant of the `connect` equality closing the 5-bar [s] (>= 2 physics steps)."""

    # --- the paper's compensator, Section VI-B ------------------------------------------------------
    paper_normal_compensator: float = 0.194 * IN_PER_LBF
    """H_n [m/N] of Section VI-B1 (our reading: 0.194 in/lbf)."""
    paper_tangential_compensator: float = 0.01 * IN_PER_LBF
    """H_t [m/N] of Section VI-B1 (our reading: 0.01 in/lbf)."""
    fig16_normal_stiffness: float = 4.0 * LBF_PER_IN
    """Kn [N/m] of the Figs. 16-17 controller (Section VI-B2: 4.0 lb/in)."""
    fig16_tangential_stiffness: float = 0.32 * LBF_PER_IN
    """Kt [N/m] of the Figs. 16-17 controller (Section VI-B2: 0.32 lb/in)."""

    def __post_init__(self) -> None:
        positive = [f.name for f in dataclasses.fields(self)
                    if f.name not in ("endpoint_length", "resolver_bits", "physics_substeps")]
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"RccParams.{name} must be a finite positive number, got {v!r}")
        if self.endpoint_length is not None and not (math.isfinite(self.endpoint_length)
                                                     and self.endpoint_length > self.coupler2_length):
            raise ValueError("RccParams.endpoint_length must exceed coupler2_length (endpoint beyond "
                             f"the link-3 joint), got {self.endpoint_length!r}")
        if not (isinstance(self.resolver_bits, int) and 4 <= self.resolver_bits <= 24):
            raise ValueError(f"RccParams.resolver_bits must be an int in [4, 24], got {self.resolver_bits!r}")
        if not (isinstance(self.physics_substeps, int) and self.physics_substeps >= 1):
            raise ValueError(f"RccParams.physics_substeps must be an int >= 1, got {self.physics_substeps!r}")
        if self.coupler3_length <= self.crank1_length:
            raise ValueError("RccParams.coupler3_length must exceed crank1_length for eq. (4)")

    # --- derived ---------------------------------------------------------------------------------
    @property
    def l5(self) -> float:
        """Endpoint distance [m]: the field, or eq. (4) when it is None."""
        if self.endpoint_length is not None:
            return self.endpoint_length
        return watt_l5(self.crank1_length, self.coupler2_length, self.coupler3_length)

    @property
    def physics_timestep(self) -> float:
        return self.control_period / self.physics_substeps

    @property
    def torque_constant(self) -> float:
        """Kt [N m/A] from the continuous-stall point (Section VI)."""
        return self.stall_torque / self.stall_current

    @property
    def torque_limit(self) -> float:
        """Torque cap [N m]: amplifier current limit times Kt, not above the peak rating."""
        return min(self.peak_torque, self.torque_constant * self.amplifier_current_limit)

    @property
    def resolver_step(self) -> float:
        """One resolver count [rad]."""
        return 2.0 * math.pi / (1 << self.resolver_bits)

    def replace(self, **changes) -> "RccParams":
        return dataclasses.replace(self, **changes)


DEFAULT_PARAMS = RccParams()
