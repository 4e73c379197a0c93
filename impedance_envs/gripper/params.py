"""Parameters of Brown's controlled-impedance gripper, the feedback gains and the grasped ball.

Source: M. K. Brown, "A Controlled Impedance Robot Gripper", AT&T Technical Journal 64(4), 1985
(``shared/seeds/000_daa154b816b95087.txt``). Section IV lists the motor and rack-and-pinion data,
Appendix B the state equation whose constants these fields carry; Section V the measured hardware.
All fields are SI. Defaults reproduce Appendix B; the hardware effects the paper observed but did not
simulate (Section V) are named fields, off by default, turned on together by :meth:`GripperParams.hardware`.

The dataclasses are frozen; :func:`dataclasses.replace` makes variants. Each is validated on
construction and raises :class:`ValueError` naming the offending field.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field, fields

import numpy as np

#: Finger travel of Section IV: "each finger to move 3.8 cm", "about 1.25 cm of travel overlap", so fully
#: open the fingers are 6.35 cm apart; closed and centered is x = 0 for both (left opens toward -x).
FULLY_OPEN = 0.03175
TRAVEL = 0.038
#: values of GripperParams.current_model (see the field's doc and the dynamics module docstring)
CURRENT_MODELS = ("listing", "first_order")


def _doc(symbol: str, text: str) -> dict:
    return {"doc": f"({symbol}) {text}"}


def _strict_fields(cls):
    """Make an unknown keyword a ValueError naming it (a dataclass would raise TypeError)."""
    init = cls.__init__
    names = frozenset(f.name for f in fields(cls))

    @functools.wraps(init)
    def __init__(self, *args, **kwargs):
        unknown = sorted(set(kwargs) - names)
        if unknown:
            raise ValueError(f"{cls.__name__} has no field {unknown[0]!r}")
        init(self, *args, **kwargs)

    cls.__init__ = __init__
    return cls


@_strict_fields
@dataclass(frozen=True)
class GripperParams:
    """Every constant of the gripper model (Brown 1985), SI units, paper symbol in each field's doc.

    The default is exactly the simulation of Appendix B (Section IV's table, the listing's ``kg``/``pg``
    and driver pole). Hardware effects (friction, detent, noise, quantization, travel limits, sampled
    control, dither) default to off; :meth:`hardware` returns the Section V configuration.
    """

    # --- Section IV: motor (published specifications) ---
    armature_resistance: float = field(default=6.12, metadata=_doc("Ra", "armature resistance [ohm], Sec. IV"))
    armature_inductance: float = field(default=2.75e-3, metadata=_doc("La", "armature inductance [H], Sec. IV"))
    emf_constant: float = field(default=0.0446, metadata=_doc("Ka", "back-EMF constant [V s/rad], Sec. IV"))
    torque_constant: float = field(default=0.0446, metadata=_doc("Km", "torque constant [N m/A], Sec. IV"))
    armature_inertia: float = field(default=1.54e-6, metadata=_doc("m", "armature inertia [kg m^2], Sec. IV"))
    armature_damping: float = field(default=2.74e-6, metadata=_doc("p", "armature damping [N m s/rad], Sec. IV"))
    # --- Section IV: rack and pinion, finger ---
    pinion_radius: float = field(default=0.0081, metadata=_doc("rg", "pinion gear radius [m], Sec. IV"))
    backlash: float = field(default=5.08e-5, metadata=_doc("H", "half-width of the gear backlash band [m]: "
                                                           "no gear force while |rg*theta - x| <= H, App. B"))
    gear_stiffness: float = field(default=4.16e6, metadata=_doc("kg", "gear tooth stiffness [N/m], App. B"))
    gear_damping: float = field(default=322.32, metadata=_doc("pg", "gear tooth damping [N s/m], App. B"))
    finger_mass: float = field(default=0.6, metadata=_doc("M", "finger (and slide) mass [kg], Sec. IV"))
    finger_damping: float = field(default=0.5, metadata=_doc("P", "finger slide damping [N s/m], Sec. IV"))
    # --- Section IV / App. B: electronics ---
    differentiator_tau: float = field(default=1e-5, metadata=_doc(
        "RC", "time constant of each RC differentiator pole [s], App. B dy[10..15]. The paper leaves RC open: "
        "Figs. 4-9 assume ideal velocity/acceleration sensing (Sec. III), which 10 us approximates; Sec. IV: "
        "100 us gives errors of about 10 % and a virtually identical response, 10 ms distorts it (Fig. 10)"))
    driver_tau: float = field(default=1.2e-4, metadata=_doc(
        "1.2e-4", "motor-driver pole [s] (about 1500 Hz, Sec. III), App. B dy[16], dy[17]"))
    current_model: str = field(default="listing", metadata=_doc(
        "-", "armature-current device: 'listing' (default) is App. B's: the current equals the clipped driver "
        "output Ia = clip(y[16], +-Imax) while the voltage Ra*Ia + La*dIa/dt + Ka*w this needs is within +-Vmax, "
        "else V = +-Vmax and the armature circuit slews the current (the listing's La*(Ia - Ia_sv)/dt in the "
        "limit dt -> 0; dynamics module docstring). 'first_order' replaces it by a current loop of time "
        "constant current_loop_tau (a study option, not the paper's model)"))
    current_loop_tau: float = field(default=1e-5, metadata=_doc(
        "tau_i", "time constant of the first-order current loop [s], used only with "
        "current_model='first_order': V = clip(Ra*Ic + Ka*w + La*(Ic - Ia)/tau_i, +-Vmax)"))
    contact_events: bool = field(default=False, metadata=_doc(
        "-", "integration option, not a constant of the model: locate the on/off events of the one-sided "
        "spring-dampers (ball contacts and gear-tooth faces, App. B: touch-down, release at the clip, "
        "penetration back to 0) inside the fixed RK4 step and split the step there (dynamics._rk4_contact_step), "
        "and count the ball's contact force just after each split in the peak and first-impact measures. Off "
        "(default): the step integrates across them (an O(h) error at each)"))
    voltage_limit: float = field(default=50.0, metadata=_doc("Vmax", "driver voltage limit [V], Sec. IV"))
    current_limit: float = field(default=8.0, metadata=_doc("Imax", "driver current limit [A], Sec. IV"))
    # --- Section V hardware effects (off by default) ---
    static_friction: float = field(default=0.0, metadata=_doc(
        "-", "static (= Coulomb) friction force of each slide [N]; Sec. V observes it, gives no value. "
        "Stick-slip law in dynamics._finger_extras"))
    friction_velocity: float = field(default=1e-4, metadata=_doc(
        "-", "half-width of the stick band of the friction law [m/s]"))
    friction_stick_tau: float = field(default=1e-3, metadata=_doc(
        "-", "time constant with which a sticking slide is brought to rest [s]"))
    detent_force: float = field(default=0.0, metadata=_doc(
        "-", "amplitude of the motor detent (cogging) force at the rack [N] (Sec. V, no value given)"))
    detent_period: float = field(default=4e-3, metadata=_doc(
        "-", "spacing of the detent wells in finger coordinates [m] (Sec. V: 'about 4 mm intervals')"))
    sensor_snr_db: float = field(default=math.inf, metadata=_doc(
        "s/n", "position-sensor signal-to-noise ratio [dB] (Sec. V: 50 dB at first, 90 dB after the fix); "
        "inf = noiseless. Signal = RMS of a full-travel sinusoid, TRAVEL/(2*sqrt(2))"))
    sensor_noise_hold: float = field(default=1e-4, metadata=_doc(
        "-", "each noise sample is held this long [s]: the sensor's ~150 us rise time (Sec. I) band-limits it"))
    command_bits: int = field(default=0, metadata=_doc(
        "-", "resolution of the position-command DACs [bits]; 0 = exact. Sec. II: 10 bits, about 40 um"))
    gain_bits: int = field(default=0, metadata=_doc(
        "-", "resolution of the gain MDACs [bits]; 0 = exact. Sec. II: 8 bits, ~90 N/m steps to 23,000 N/m"))
    travel_limits: bool = field(default=False, metadata=_doc(
        "-", "end stops at the ends of each finger's 3.8 cm travel (Sec. IV; 1.25 cm overlap)"))
    stop_stiffness: float = field(default=1e6, metadata=_doc("-", "end-stop contact stiffness [N/m]"))
    stop_damping: float = field(default=500.0, metadata=_doc("-", "end-stop contact damping [N s/m]"))
    control_sample_rate: float = field(default=0.0, metadata=_doc(
        "-", "if > 0, the current command is sampled and held at this rate [Hz] (Sec. IV: the drivers "
        "modelled as zero-order sample and hold; about 5 kHz is needed)"))
    dither_amplitude: float = field(default=0.0, metadata=_doc(
        "-", "amplitude of a sinusoidal dither added to each current command [A] (Sec. V)"))
    dither_frequency: float = field(default=500.0, metadata=_doc("-", "dither frequency [Hz]"))
    # --- environment input (not a gripper constant): the robot arm carrying the gripper ---
    arm_acceleration: float = field(default=0.0, metadata=_doc(
        "-", "amplitude of a sinusoidal sideways acceleration of the gripper body by the arm [m/s^2] (Sec. IV: "
        "'the fingers of the gripper will swing from side to side under the acceleration influence of the arm "
        "motion'); enters as the pseudo-force -m*alpha on fingers and ball"))
    arm_frequency: float = field(default=1.0, metadata=_doc("-", "frequency of the arm acceleration [Hz]"))
    # --- ranges of the programmable gains (Sec. II), used for 8-bit quantization and by the envs ---
    max_position_gain: float = field(default=23000.0 / (0.0446 / 0.0081), metadata=_doc(
        "c_max", "full scale of the position-gain MDAC [A/m]: 23,000 N/m at Km/rg (Sec. II)"))
    max_velocity_gain: float = field(default=50.0, metadata=_doc(
        "b_max", "full scale of the velocity-gain MDAC [A s/m] (not given; covers critical damping (29) "
        "at c_max, 43.4 A s/m)"))
    max_cm_position_gain: float = field(default=2000.0, metadata=_doc(
        "f_max", "full scale of the common-mode position MDAC, |f| <= f_max [A/m] (not given)"))
    max_cm_velocity_gain: float = field(default=30.0, metadata=_doc(
        "e_max", "full scale of the common-mode velocity MDAC, |e| <= e_max [A s/m] (not given)"))

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type in ("str",):
                if v not in CURRENT_MODELS:
                    raise ValueError(f"GripperParams.{f.name} must be one of {CURRENT_MODELS}, got {v!r}")
                continue
            if f.type in ("bool",):
                if not isinstance(v, (bool, np.bool_)):
                    raise ValueError(f"GripperParams.{f.name} must be a bool, got {v!r}")
                continue
            if f.type in ("int",):
                if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0 or v > 24:
                    raise ValueError(f"GripperParams.{f.name} must be an integer in [0, 24], got {v!r}")
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"GripperParams.{f.name} must be a number, got {v!r}")
            if math.isnan(v) or v < 0:
                raise ValueError(f"GripperParams.{f.name} must be >= 0 and not NaN, got {v!r}")
            if math.isinf(v) and f.name != "sensor_snr_db":
                raise ValueError(f"GripperParams.{f.name} must be finite, got {v!r}")
        for name in ("armature_resistance", "armature_inductance", "torque_constant", "armature_inertia",
                     "pinion_radius", "finger_mass", "differentiator_tau", "driver_tau", "current_loop_tau",
                     "voltage_limit", "current_limit", "friction_velocity", "friction_stick_tau", "detent_period",
                     "sensor_noise_hold", "max_position_gain", "max_velocity_gain", "max_cm_position_gain",
                     "max_cm_velocity_gain"):
            if getattr(self, name) <= 0:
                raise ValueError(f"GripperParams.{name} must be > 0, got {getattr(self, name)!r}")

    # --- derived quantities (one place for each) ---
    @property
    def force_per_amp(self) -> float:
        """Km/rg [N/A]: rack force per ampere of armature current (Sec. II, (17)-(18) with Kt -> Km/rg)."""
        return self.torque_constant / self.pinion_radius

    @property
    def reflected_armature_mass(self) -> float:
        """m/rg^2 [kg]: armature inertia seen at the rack."""
        return self.armature_inertia / self.pinion_radius**2

    @property
    def effective_mass(self) -> float:
        """M + m/rg^2 [kg]: the moving mass one finger servo drives (Sec. II (17); Sec. V (26))."""
        return self.finger_mass + self.reflected_armature_mass

    @property
    def mechanical_damping(self) -> float:
        """P + p/rg^2 [N s/m]: slide plus armature damping at the rack (the k2 term of (29))."""
        return self.finger_damping + self.armature_damping / self.pinion_radius**2

    @property
    def sensor_noise_rms(self) -> float:
        """RMS position noise [m] for :attr:`sensor_snr_db` (0 when noiseless)."""
        if math.isinf(self.sensor_snr_db):
            return 0.0
        return TRAVEL / (2.0 * math.sqrt(2.0)) * 10.0 ** (-self.sensor_snr_db / 20.0)

    @property
    def finger_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((left min, left max), (right min, right max)) [m]: 3.8 cm of travel from fully open (Sec. IV)."""
        return ((-FULLY_OPEN, -FULLY_OPEN + TRAVEL), (FULLY_OPEN - TRAVEL, FULLY_OPEN))

    @classmethod
    def hardware(cls, sensor_snr_db: float = 90.0, dither: bool = False, **overrides) -> GripperParams:
        """The gripper as built (Sec. V), with the effects the simulation of Sec. IV left out.

        Measured masses: finger + slide 137 g (translating mass M), motor + gear inertia 1.77e-6 kg m^2;
        together 164 g at the rack, the k/omega1^2 = 3900/154.2^2 of Sec. V. Sensor noise at
        ``sensor_snr_db`` (50 dB before, 90 dB after the sensor fix). 10-bit commands, 8-bit gains, end stops.
        Friction and detent magnitudes are not given by the paper; 0.2 N each is an assumption that gives the
        sub-millimetre positioning errors Sec. V describes at low position gain (0.73 mm at c = 50 A/m).
        ``dither=True`` adds the fix of Sec. V: 0.2 A at 200 Hz on each current command, which frees the slides
        (tests/test_gripper_hardware.py).
        """
        values = dict(
            finger_mass=0.137,
            armature_inertia=1.77e-6,
            differentiator_tau=1e-4,
            sensor_snr_db=sensor_snr_db,
            command_bits=10,
            gain_bits=8,
            travel_limits=True,
            static_friction=0.2,
            detent_force=0.2,
        )
        if dither:
            values.update(dither_amplitude=0.2, dither_frequency=200.0)
        values.update(overrides)
        return cls(**values)

    def replace(self, **changes) -> GripperParams:
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"GripperParams has no field {sorted(unknown)[0]!r}")
        return dataclasses.replace(self, **changes)

    def quantize_command(self, u: np.ndarray | float) -> np.ndarray | float:
        """Round position commands to the DAC grid: 2**command_bits levels over the 3.8 cm travel."""
        if self.command_bits == 0:
            return u
        from impedance_envs.gripper.quantize import dac_round

        lsb = TRAVEL / (2**self.command_bits - 1)
        return dac_round(np.asarray(u, dtype=np.float64), lsb) if np.ndim(u) else float(dac_round(float(u), lsb))


@_strict_fields
@dataclass(frozen=True)
class Gains:
    """Feedback gains of Fig. 2 / App. B, with the listing's signs and units.

    The current command of App. B dy[16] is
    ``-a*acc1 - b*vel1 + (c+f)*(u1-x1) - d*acc_cm - e*vel_cm + f*(u2-x2)``, acc/vel the differentiator
    estimates, ``_cm`` of x1 + x2. Negative ``a`` is positive acceleration feedback: it lowers the effective
    mass by |a|*Km/rg (Sec. II (17)).
    """

    a: float = field(default=0.0, metadata={"doc": "acceleration gain [A s^2/m]"})
    b: float = field(default=0.0, metadata={"doc": "velocity gain [A s/m]"})
    c: float = field(default=0.0, metadata={"doc": "position gain [A/m]"})
    d: float = field(default=0.0, metadata={"doc": "common-mode acceleration gain [A s^2/m]"})
    e: float = field(default=0.0, metadata={"doc": "common-mode velocity gain [A s/m]"})
    f: float = field(default=0.0, metadata={"doc": "common-mode position gain [A/m]"})

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"Gains.{f.name} must be a number, got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"Gains.{f.name} must be finite, got {v!r}")

    def to_array(self) -> np.ndarray:
        return np.array([self.a, self.b, self.c, self.d, self.e, self.f], dtype=np.float64)

    def replace(self, **changes) -> Gains:
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"Gains has no field {sorted(unknown)[0]!r}")
        return dataclasses.replace(self, **changes)

    def quantized(self, params: GripperParams) -> Gains:
        """Round b, c, e, f to the MDAC grids (``params.gain_bits``; Sec. II). ``a`` is a trimmer (Sec. II) and
        ``d`` is not used on the hardware: both pass unchanged. Values are clipped to the MDAC range."""
        if params.gain_bits == 0:
            return self
        from impedance_envs.gripper.quantize import mdac_round

        levels = float(2**params.gain_bits - 1)
        return dataclasses.replace(
            self,
            b=float(mdac_round(self.b, params.max_velocity_gain, levels, False)),
            c=float(mdac_round(self.c, params.max_position_gain, levels, False)),
            e=float(mdac_round(self.e, params.max_cm_velocity_gain, levels, True)),
            f=float(mdac_round(self.f, params.max_cm_position_gain, levels, True)),
        )


@_strict_fields
@dataclass(frozen=True)
class Ball:
    """The grasped object of Sec. IV: a rubber ball rolling on the table without friction, touched by each
    finger through a one-sided spring-damper (the force never pulls, App. B f2/f3)."""

    radius: float = field(default=0.01, metadata=_doc("R", "ball radius [m]"))
    mass: float = field(default=0.5, metadata=_doc("m3", "ball mass [kg]"))
    stiffness: float = field(default=1e4, metadata=_doc("k3", "contact stiffness [N/m]"))
    damping: float = field(default=1.0, metadata=_doc("p3", "contact damping [N s/m]"))
    position: float = field(default=0.0, metadata=_doc("y[8]", "initial centre position, global x [m]"))

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"Ball.{f.name} must be a number, got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"Ball.{f.name} must be finite, got {v!r}")
        for name in ("radius", "mass", "stiffness"):
            if getattr(self, name) <= 0:
                raise ValueError(f"Ball.{name} must be > 0, got {getattr(self, name)!r}")
        if self.damping < 0:
            raise ValueError(f"Ball.damping must be >= 0, got {self.damping!r}")
        if abs(self.position) + self.radius > FULLY_OPEN:
            raise ValueError(
                f"Ball.position {self.position!r} with radius {self.radius!r} does not fit between the open "
                f"fingers at +-{FULLY_OPEN} m")

    @classmethod
    def from_dict(cls, d: dict) -> Ball:
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f"Ball has no field {sorted(unknown)[0]!r}")
        return cls(**d)

    def to_dict(self) -> dict:
        # the fields are plain numbers: no deep copy (dataclasses.asdict's cost 0.2 ms at every env reset)
        return {f.name: getattr(self, f.name) for f in fields(self)}


def critical_velocity_gain(c: float, params: GripperParams = GripperParams(), a: float = 0.0) -> float:
    """Velocity gain b for critical damping at position gain c: Brown (1985) eq. (29), b = k1*sqrt(c) - k2.

    From Sec. II (17): the finger servo is a spring c*Km/rg, a damper P + p/rg^2 + b*Km/rg and a mass
    M + m/rg^2 + a*Km/rg. Critical damping, 2*sqrt(k*m) = damping, gives k1 = 2*sqrt(m_eff*rg/Km) and
    k2 = (P + p/rg^2)*rg/Km. With the paper's data c = 500 A/m gives b = 14.95 A s/m (Sec. IV). ``a`` (default 0,
    as the paper's runs) includes the mass change of acceleration feedback.
    """
    if not (c >= 0 and math.isfinite(c)):
        raise ValueError(f"position gain c must be finite and >= 0, got {c!r}")
    k1, k2 = critical_damping_constants(params, a)
    return k1 * math.sqrt(c) - k2


def critical_damping_constants(params: GripperParams = GripperParams(), a: float = 0.0) -> tuple[float, float]:
    """(k1, k2) of eq. (29) for ``params`` (see :func:`critical_velocity_gain`)."""
    kf = params.force_per_amp
    m = params.effective_mass + a * kf
    if m <= 0:
        raise ValueError(f"acceleration gain a={a!r} makes the effective mass {m:.4g} kg non-positive")
    return 2.0 * math.sqrt(m / kf), params.mechanical_damping / kf
