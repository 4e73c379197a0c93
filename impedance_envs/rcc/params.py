"""Parameters of the active RCC (H. Kazerooni, IEEE J. Robotics Automat. 4(3), 1988).

One frozen record, SI units. Every field's docstring gives the paper's symbol, section and equation
where the value comes from; values the paper does not give are marked *assumption* with the reason.
Inches and pounds appear only where the paper is quoted, through the constants below.

Reading of Section VI (a parameter, ``RccParams.sh_reading``)
-------------------------------------------------------------
Section VI prints S = 0.7 (normal) and 0.197 (tangential) in/lbf (VI-A), H = 0.01 (normal) and 0.194
(tangential) in/lbf, and S + H = 0.39 (normal) and 0.7 (tangential) in/lbf (VI-B1). These cannot all
hold: 0.7 + 0.01 != 0.39. Two readings change the fewest direction labels:

================ ============================== ============================== =========================
reading          normal S / H [in/lbf]          tangential S / H [in/lbf]      what it changes
================ ============================== ============================== =========================
printed_axes     0.7 / 0.01   (S + H = 0.71)    0.197 / 0.194 (S + H = 0.391)  S + H sentence transposed
sum_consistent   0.197 / 0.194 (S + H = 0.391)  0.7 / 0.01   (S + H = 0.71)    S and H sentences swapped
================ ============================== ============================== =========================

The choice is made by counting the printed numbers each reading keeps, measured on the simulated device
(:func:`impedance_envs.rcc.figures.sh_reading_scorecard`, tested in tests/test_rcc_reproduction.py).
Of ten printed numbers (S_n, S_t, H_n, H_t, (S + H)_n, (S + H)_t, the 15 Hz G bandwidth on each axis
with critically damped joint loops, and the Figs. 16/17 stiffnesses Kn = 4.0, Kt = 0.32 lbf/in
realised by a constant H stable against a stiff wall), ``printed_axes`` keeps 6 and
``sum_consistent`` keeps 4. ``printed_axes`` is the default. It also gives equal joint gains
(kp = J11^2/S_t = 0.471 and J22^2/S_n = 0.476 N m/rad: the same loop on two identical motors, as
Section VI describes), where ``sum_consistent`` needs a 12.8x difference. Against it: its normal
direction (S + H = 0.71 in/lbf) is more compliant than its tangential one (0.391), the reverse of what
Section IV asks for, and Fig. 16's Kn = 4.0 lbf/in then needs a negative H_n = 0.25 - 0.7 = -0.45 in/lbf
(stable in this loop: the H path feeds the proportional term only, and |H_n| < S_n). The claims table
(``python -m eval.reproduce_kazerooni1988``) counts the other way: ``sum_consistent`` passes more of
its simulated rows (Fig. 16 as run, the paper's H_t against a stiff wall, (14) on the normal axis).
Under ``printed_axes`` Fig. 17's Kt = 0.32 lbf/in needs H_t = 2.93 in/lbf, beyond the tangential
loop's stability limit, which also spoils Fig. 16 run with the same controller, and H_t = 0.194 in/lbf
is unstable against a 1e5 N/m wall. The default follows the count of printed numbers;
``sh_reading="sum_consistent"`` gives the other device. The environments keep the
``sum_consistent`` device they were sized for (:data:`ENV_PARAMS`).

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


#: The two readings of Section VI (module docstring): (S_n, S_t, H_n, H_t) [in/lbf] as quoted.
SH_READINGS: dict[str, tuple[float, float, float, float]] = {
    "printed_axes": (0.7, 0.197, 0.01, 0.194),
    "sum_consistent": (0.197, 0.7, 0.194, 0.01),
}
_SH_FIELDS = ("normal_sensitivity", "tangential_sensitivity", "paper_normal_compensator",
              "paper_tangential_compensator")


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
    sh_reading: str = "printed_axes"
    """Which reading of Section VI's S and H sentences fills the four fields below when they are None:
    ``"printed_axes"`` (default) or ``"sum_consistent"`` (module docstring, :data:`SH_READINGS`)."""
    normal_sensitivity: float | None = None
    """S_n [m/N]: DC endpoint compliance of the position loop along Xn (Section VI-A; None -> the
    ``sh_reading`` value). Sets motor 2's proportional gain kp2 = J22^2 / S_n."""
    tangential_sensitivity: float | None = None
    """S_t [m/N]: DC endpoint compliance along Xt (Section VI-A; None -> the ``sh_reading`` value);
    kp1 = J11^2 / S_t."""
    servo_damping_ratio: float = 1.0
    """Damping ratio of each joint PD loop, kd_i = 2 zeta sqrt(kp_i j_i) (*assumption*: the paper gives
    no damping; critical damping is the usual choice for a position loop without overshoot). The G
    bandwidth then follows from S and the linkage inertia and is compared with the paper's 15 Hz."""
    servo_bandwidth: float | None = None
    """Optional -3 dB bandwidth target of G [Hz]: when set, kd_i is raised (never lowered) to place
    |G| at -3 dB there. None (default): the paper's 15 Hz is a result, not an input."""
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
    paper_normal_compensator: float | None = None
    """H_n [m/N] of Section VI-B1 (None -> the ``sh_reading`` value)."""
    paper_tangential_compensator: float | None = None
    """H_t [m/N] of Section VI-B1 (None -> the ``sh_reading`` value)."""
    fig16_normal_stiffness: float = 4.0 * LBF_PER_IN
    """Kn [N/m] of the Figs. 16-17 controller (Section VI-B2: 4.0 lb/in)."""
    fig16_tangential_stiffness: float = 0.32 * LBF_PER_IN
    """Kt [N/m] of the Figs. 16-17 controller (Section VI-B2: 0.32 lb/in)."""

    def __post_init__(self) -> None:
        if not isinstance(self.sh_reading, str) or self.sh_reading not in SH_READINGS:
            raise ValueError(f"RccParams.sh_reading must be one of {sorted(SH_READINGS)}, got {self.sh_reading!r}")
        for name, value in zip(_SH_FIELDS, SH_READINGS[self.sh_reading], strict=True):
            if getattr(self, name) is None:
                object.__setattr__(self, name, value * IN_PER_LBF)
        if self.servo_bandwidth is not None and not (isinstance(self.servo_bandwidth, (int, float))
                                                     and math.isfinite(self.servo_bandwidth)
                                                     and self.servo_bandwidth > 0):
            raise ValueError(f"RccParams.servo_bandwidth must be None or a finite positive number, "
                             f"got {self.servo_bandwidth!r}")
        positive = [f.name for f in dataclasses.fields(self)
                    if f.name not in ("endpoint_length", "resolver_bits", "physics_substeps", "sh_reading",
                                      "servo_bandwidth")]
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

    def replace(self, **changes) -> RccParams:
        """A copy with ``changes``. Changing ``sh_reading`` refills the S and H fields from the new
        reading unless they are given too (``dataclasses.replace`` would carry the old values over)."""
        if "sh_reading" in changes:
            for name in _SH_FIELDS:
                changes.setdefault(name, None)
        return dataclasses.replace(self, **changes)


DEFAULT_PARAMS = RccParams()

ENV_PARAMS = RccParams(sh_reading="sum_consistent", servo_bandwidth=15.0)
"""Default parameters of ``RccContact-v0`` and ``RccDeburr-v0``: the ``sum_consistent`` reading with kd
raised to a 15 Hz bandwidth, the device the environments' task ranges were sized for and their agents
trained on. With :data:`DEFAULT_PARAMS` (``printed_axes``, S_n = 0.7 in/lbf = 4.0e-3 m/N) RccContact's
1.0-1.6 N targets are out of reach of its 4 mm command against a wall 0.5-1.5 mm away (at H = 0,
F <= 3.5e-3 m / 4.0e-3 m/N = 0.875 N); the environments keep these parameters until their ranges
are re-sized for that reading. Pass ``params=`` to use another device."""
