"""Figures of Brown (1985), Secs. IV-V: the runs' settings, the parameter sweeps, the measures read off them,
and paper-style plot pages. The claim rows of :mod:`impedance_envs.gripper.claims` are read off these runs;
``eval/reproduce_brown1985.py`` writes them and ``tests/test_brown1985_reproduction.py`` asserts them, so a
number in the table and the number a test asserts come from the same code.

Every run goes through :func:`impedance_envs.gripper.simulate` (the one copy of the physics). Settings are
the paper's where it gives them; where it is silent the choice is stated in the run's ``notes``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from collections.abc import Callable

import numpy as np

from impedance_envs.gripper.control import exponential_reference
from impedance_envs.gripper.metrics import first_impact, settle_time
from impedance_envs.gripper.params import (FULLY_OPEN, Ball, Gains, GripperParams, critical_velocity_gain)
from impedance_envs.gripper.sim import Trajectory, simulate

# --- settings given by the paper (Sec. IV) ---
#: Fig. 5 / 6 / 7 ball: "a 2-cm diameter ball weighing 0.5 kg", "positioned 1 cm off-center toward the right
#: finger", stiffness 1e4 N/m and damping 1 N s/m (the fixed values of the Fig. 6b and Fig. 7 series).
PAPER_BALL = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)
#: "position feedback gain was set to 500 amps per meter", "critical damping ... 14.95 A-s/m" (Sec. IV).
PAPER_C = 500.0
PAPER_B = 14.95
#: Fig. 5b / 6 / 7: "0.11 A-s^2/m" of positive acceleration feedback, i.e. a = -0.11 with App. B's signs.
PAPER_A = -0.11
#: Length of each single-run figure [s] (long enough for the Fig. 5 grip to settle).
FIGURE_DURATION = 0.25
#: Fig. 4: "the gear backlash was set to 1 mm". Read as the listing's H (the Sec. IV table calls H itself
#: "Pinion gear backlash", 5.08e-5 m), i.e. a dead band of +-1 mm, 2 mm of free play in all.
FIG4_BACKLASH = 1e-3
#: Fig. 4b: velocity gain "somewhat less than critically damped" (a few percent overshoot): 0.7 x eq. (29).
FIG4B_DAMPING_FRACTION = 0.7
#: Figs. 9-10: common-mode gains (not given by the paper). f = 1000 A/m makes the common-mode stiffness
#: c + 2f = 2500 A/m five times the differential c = 500 A/m (App. B: common-mode terms act on x1 + x2);
#: e = 5 A s/m is the value of a coarse scan (0-12.5) that leaves the least common-mode residual after
#: 0.1 s; more e makes the fingers rigid against the ringing ball (see the report).
FIG9_E = 5.0
FIG9_F = 1000.0
#: Fig. 10: "circuit time constants of 10 ms"; Sec. IV: 100 us gives errors of about 10 percent.
FIG10_TAU = 1e-2
SMALL_TAU = 1e-4


@dataclass(frozen=True)
class FigureRun:
    """One single-run figure of the paper: the arguments of :func:`simulate` and what was chosen."""

    key: str
    title: str
    gains: Gains
    ball: Ball | None
    reference: object
    params: GripperParams
    duration: float = FIGURE_DURATION
    notes: str = ""

    def simulate(self, **kwargs) -> Trajectory:
        return simulate(self.duration, self.gains, self.ball, self.reference, self.params, **kwargs)


def closing_exponential() -> Callable[[float], tuple[float, float]]:
    """Fig. 8: 50 ms exponential commands from fully open to closed (Sec. IV)."""
    return exponential_reference((-FULLY_OPEN, FULLY_OPEN), (0.0, 0.0))


def paper_runs() -> dict[str, FigureRun]:
    """The single-run figures 4a, 4b, 5a, 5b, 8, 9, 10 (and 10 at 100 us for comparison)."""
    base = GripperParams()
    b4 = FIG4B_DAMPING_FRACTION * critical_velocity_gain(PAPER_C, base)
    g5a = Gains(b=PAPER_B, c=PAPER_C)
    g5b = Gains(a=PAPER_A, b=PAPER_B, c=PAPER_C)
    g9 = Gains(b=PAPER_B, c=PAPER_C, e=FIG9_E, f=FIG9_F)
    backlash = base.replace(backlash=FIG4_BACKLASH)
    runs = [
        FigureRun("fig4a", "Fig. 4a: step response, position feedback only (backlash H = 1 mm)",
                  Gains(c=PAPER_C), None, (0.0, 0.0), backlash,
                  notes="c = 500 A/m, b = 0, no ball (the paper gives no gains for Fig. 4)"),
        FigureRun("fig4b", "Fig. 4b: step response, position and velocity feedback (backlash H = 1 mm)",
                  Gains(b=b4, c=PAPER_C), None, (0.0, 0.0), backlash,
                  notes=f"c = 500 A/m, b = {FIG4B_DAMPING_FRACTION} x eq. (29) = {b4:.2f} A s/m, no ball"),
        FigureRun("fig5a", "Fig. 5a: damped closure, position and velocity feedback", g5a, PAPER_BALL, (0.0, 0.0),
                  base, notes="c = 500, b = 14.95, ball r 1 cm, 0.5 kg, 1e4 N/m, 1 N s/m at +1 cm (Sec. IV)"),
        FigureRun("fig5b", "Fig. 5b: damped closure with acceleration feedback (a = -0.11)", g5b, PAPER_BALL,
                  (0.0, 0.0), base, notes="as Fig. 5a with a = -0.11 A s^2/m (Sec. IV)"),
        FigureRun("fig8", "Fig. 8: damped closure, 50 ms exponential inputs, acceleration feedback", g5b,
                  PAPER_BALL, closing_exponential(), base, notes="Fig. 5b gains; commands 50 ms exponentials"),
        FigureRun("fig9", "Fig. 9: damped closure with common-mode feedback", g9, PAPER_BALL, (0.0, 0.0), base,
                  notes=f"Fig. 5a gains plus e = {FIG9_E} A s/m, f = {FIG9_F} A/m (chosen; not in the paper)"),
        FigureRun("fig10", "Fig. 10: as Fig. 9 with 10 ms differentiator time constants", g9, PAPER_BALL,
                  (0.0, 0.0), base.replace(differentiator_tau=FIG10_TAU), notes="RC = 10 ms (Sec. IV)"),
        FigureRun("fig10_100us", "Fig. 10 comparison: as Fig. 9 with 100 us differentiator time constants", g9,
                  PAPER_BALL, (0.0, 0.0), base.replace(differentiator_tau=SMALL_TAU), notes="RC = 100 us"),
    ]
    return {r.key: r for r in runs}


# ----------------------------------------------------------------------------------------------------------
# Measures read off a trajectory
# ----------------------------------------------------------------------------------------------------------

def gear_face_switch_times(traj: Trajectory, side: int) -> np.ndarray:
    """Times at which the pinion changes from one tooth face to the other (App. B gear force: contact while
    |rg*theta - x| > H, the sign of the slip telling which face). Sec. IV, Fig. 4b: "the gear must continually
    switch faces to maintain the finger in position"."""
    p = traj.params
    slip = p.pinion_radius * traj.motor_angle[:, side] - traj.finger_position[:, side]
    face = np.where(slip > p.backlash, 1, np.where(slip < -p.backlash, -1, 0))
    touching = face != 0
    f, t = face[touching], traj.time[touching]
    return t[1:][f[1:] != f[:-1]]


def static_grip(traj: Trajectory, window: float = 0.02) -> float:
    """Final static grip force [N]: mean of both fingers' contact force over the last ``window`` seconds."""
    m = traj.time >= traj.time[-1] - window
    return float(traj.contact_force[m].mean())


def grip_ripple(traj: Trajectory, window: float = 0.05) -> float:
    """Standard deviation of the contact forces over the last ``window`` seconds [N] (static-grip ripple)."""
    m = traj.time >= traj.time[-1] - window
    return float(traj.contact_force[m].std(axis=0).mean())


def common_mode_residual(traj: Trajectory, t_from: float) -> float:
    """RMS of the common-mode finger position (x1 + x2)/2 after ``t_from`` [m] (Sec. IV, Fig. 9: the
    "common-mode finger oscillation under the influence of the ball vibration"); the target centre is 0."""
    cm = traj.finger_position.mean(axis=1)[traj.time >= t_from]
    return float(np.sqrt(np.mean(cm**2)))


def differentiator_errors(traj: Trajectory, side: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Relative errors of the RC velocity and acceleration estimates (App. B dy[10]-dy[13]) against the true
    finger velocity and acceleration, each normalised by the peak of the true signal (Fig. 10's log error
    plots are of these, right finger by default)."""
    v, a = traj.finger_velocity[:, side], traj.finger_acceleration[:, side]
    ev = np.abs(traj.velocity_estimate[:, side] - v) / max(np.abs(v).max(), 1e-300)
    ea = np.abs(traj.acceleration_estimate[:, side] - a) / max(np.abs(a).max(), 1e-300)
    return ev, ea


def typical_differentiator_error(traj: Trajectory, side: int = 1, quantile: float = 0.9) -> tuple[float, float]:
    """The ``quantile`` over time of :func:`differentiator_errors` (the paper: errors "typically no more than
    about 10 percent" at 100 us)."""
    ev, ea = differentiator_errors(traj, side)
    return float(np.quantile(ev, quantile)), float(np.quantile(ea, quantile))


def resonance(time: np.ndarray, x: np.ndarray, target: float) -> tuple[float, float]:
    """Undamped resonance omega_n [rad/s] and decay rate sigma [1/s] of an underdamped step response.

    The damped frequency comes from the mean spacing of the zero crossings of x - target, the decay from the
    first and last half-cycle peaks: Sec. V eq. (25), b = (2m/T) ln(x1/x2), is sigma = b/(2m) = ln(x1/x2)/T;
    then omega_n^2 = omega_d^2 + sigma^2 (eq. (24) is omega_n^2 = k/m)."""
    d = np.asarray(x) - target
    s = np.sign(d)
    idx = np.flatnonzero(s[1:] * s[:-1] < 0)
    if idx.size < 3:
        raise ValueError("resonance: fewer than three zero crossings; not an underdamped response")
    tc = time[idx] - d[idx] * (time[idx + 1] - time[idx]) / (d[idx + 1] - d[idx])
    half = float(np.mean(np.diff(tc)))
    peaks = np.array([np.abs(d[idx[i]:idx[i + 1] + 1]).max() for i in range(idx.size - 1)])
    sigma = float(np.log(peaks[0] / peaks[-1]) / ((peaks.size - 1) * half)) if peaks.size > 1 else 0.0
    wd = math.pi / half
    return math.sqrt(wd**2 + sigma**2), sigma


def spring_from_two_masses(m1: float, omega1: float, omega2: float) -> float:
    """Sec. V eq. (27): k = m1 / (1/omega1^2 - 1/omega2^2), omega2 the resonance with m1 removed."""
    return m1 / (1.0 / omega1**2 - 1.0 / omega2**2)


# ----------------------------------------------------------------------------------------------------------
# Sweeps of Figs. 6a, 6b, 7: ratio of first-impact peaks with / without acceleration feedback
# ----------------------------------------------------------------------------------------------------------

#: Sweep step and record interval [s]. With large ball damping (1e3-1e4 N s/m) the contact time constant
#: (reduced mass)/p3 is ~30 us: at the 10 us default the Fig. 6b ratio at 1e4 N s/m is 1.10, at 5, 2.5 and
#: 1.25 us it is 0.8645 +- 0.0001 (checked when this was written), so the sweeps run at 5 us, every step recorded.
SWEEP_STEP = 5e-6


@dataclass
class Sweep:
    key: str
    title: str
    xlabel: str
    x: np.ndarray
    without: np.ndarray  #: first-impact peak [N], a = 0
    with_: np.ndarray  #: first-impact peak [N], a = PAPER_A
    notes: str = ""

    @property
    def ratio(self) -> np.ndarray:
        return self.with_ / self.without


def first_contact(gains: Gains, ball: Ball, duration: float, params: GripperParams | None = None,
                  initial: tuple[float, float] | None = None) -> tuple[float, float]:
    """(peak force [N] of the first finger-ball contact, Sec. IV's measure :func:`metrics.first_impact`;
    touch-down speed [m/s]: the speed of that finger at its first sample in contact). ``params`` default:
    App. B's (``GripperParams()``); ``initial``: start positions, default fully open."""
    traj = simulate(duration, gains, ball, (0.0, 0.0), GripperParams() if params is None else params,
                    step=SWEEP_STEP, sample_interval=SWEEP_STEP, initial=initial)
    fi = first_impact(traj.time, traj.contact_force)
    if fi is None:
        raise ValueError(f"no contact within duration {duration} s (gains {gains})")
    i0 = int(np.searchsorted(traj.time, fi.time))
    return fi.peak, float(abs(traj.finger_velocity[i0, fi.side]))


def first_impact_peak(gains: Gains, ball: Ball, duration: float, params: GripperParams = GripperParams()) -> float:
    """Peak force of the first finger-ball contact (Sec. IV's measure, :func:`metrics.first_impact`)."""
    return first_contact(gains, ball, duration, params)[0]


def impact_ratio(gains: Gains, ball: Ball, duration: float, a: float = PAPER_A,
                 params: GripperParams = GripperParams()) -> tuple[float, float]:
    """(first-impact peak without, with acceleration feedback ``a``), same b and c (as Fig. 5's pair)."""
    return (first_impact_peak(gains.replace(a=0.0), ball, duration, params),
            first_impact_peak(gains.replace(a=a), ball, duration, params))


def _closing_time(c: float, params: GripperParams) -> float:
    """Time long enough for the first contact to happen and end at position gain c: ~8 servo time
    constants 1/omega (omega^2 = c Km/rg / (M + m/rg^2), Sec. II (17)), at least 0.08 s."""
    omega = math.sqrt(c * params.force_per_amp / params.effective_mass)
    return max(0.08, 8.0 / omega)


def _sweep(key, title, xlabel, xs, make, progress, notes) -> Sweep:
    w, a = np.empty(len(xs)), np.empty(len(xs))
    it = progress(xs, desc=key) if progress else xs
    for i, xv in enumerate(it):
        gains, ball, duration = make(xv)
        w[i], a[i] = impact_ratio(gains, ball, duration)
    return Sweep(key, title, xlabel, np.asarray(xs, dtype=float), w, a, notes)


def sweep_ball_stiffness(values=None, progress=None) -> Sweep:
    """Fig. 6a: ball stiffness 1e2-1e6 N/m (default 9 log-spaced values), ball damping 1 N s/m, c = 500,
    b = 14.95, a = -0.11 vs 0."""
    values = np.logspace(2, 6, 9) if values is None else values

    def make(k):
        return Gains(b=PAPER_B, c=PAPER_C), dataclasses.replace(PAPER_BALL, stiffness=float(k)), 0.08
    return _sweep("fig6a", "Fig. 6a: peak impact force ratio vs ball stiffness", "ball stiffness [N/m]",
                  values, make, progress, "ball damping 1 N s/m, c = 500 A/m, b = 14.95 A s/m")


def sweep_ball_damping(values=None, progress=None) -> Sweep:
    """Fig. 6b: ball damping 0.01-1e4 N s/m (default 7 log-spaced values), stiffness 1e4 N/m, c = 500,
    b = 14.95."""
    values = np.logspace(-2, 4, 7) if values is None else values

    def make(p):
        return Gains(b=PAPER_B, c=PAPER_C), dataclasses.replace(PAPER_BALL, damping=float(p)), 0.08
    return _sweep("fig6b", "Fig. 6b: peak impact force ratio vs ball damping", "ball damping [N s/m]",
                  values, make, progress, "ball stiffness 1e4 N/m, c = 500 A/m, b = 14.95 A s/m")


#: Fig. 7 robustness: the free finger rattles in the gear backlash on its way in, so the first-impact ratio at
#: low gain depends on the rattle's phase at touch-down. Start positions perturbed by up to this [m] ...
START_SPREAD = 2e-4
#: ... in this many random samples (fixed seed), besides the nominal fully open start.
START_SAMPLES = 6
START_SEED = 0


@dataclass
class RobustSweep:
    """Fig. 7 over perturbed start positions: column 0 of each array is the nominal start (fully open), the
    others start ``offsets`` [m] (left, right; positive = closer to the centre) inside it."""

    key: str
    title: str
    xlabel: str
    x: np.ndarray
    offsets: np.ndarray  #: (n_samples, 2) start offsets [m], row 0 = (0, 0)
    without: np.ndarray  #: (len(x), n_samples) first-impact peak [N], a = 0
    with_: np.ndarray  #: same with a = PAPER_A
    touchdown_without: np.ndarray  #: finger speed at first contact [m/s], a = 0
    touchdown_with: np.ndarray  #: same with a = PAPER_A
    notes: str = ""

    @property
    def ratio(self) -> np.ndarray:
        return self.with_ / self.without

    @property
    def mean_ratio(self) -> np.ndarray:
        return self.ratio.mean(axis=1)

    @property
    def spread(self) -> np.ndarray:
        """Standard deviation of the ratio over the start samples."""
        return self.ratio.std(axis=1)

    @property
    def touchdown_ratio(self) -> np.ndarray:
        """Mean touch-down speed with / without acceleration feedback."""
        return self.touchdown_with.mean(axis=1) / self.touchdown_without.mean(axis=1)

    def best(self) -> int:
        """Index of the gain with the smallest mean ratio."""
        return int(np.argmin(self.mean_ratio))


def start_offsets(n: int = START_SAMPLES, spread: float = START_SPREAD, seed: int = START_SEED) -> np.ndarray:
    """(n + 1, 2) start offsets [m]: (0, 0), then n uniform in [-spread, spread] per finger (``seed``)."""
    rng = np.random.default_rng(seed)
    return np.vstack([np.zeros((1, 2)), rng.uniform(-spread, spread, size=(n, 2))])


#: Fig. 7's gains [A/m]: the paper's 10-5000, finer where its optimum (50-200) lies.
FIG7_GAINS = (10, 20, 30, 50, 70, 100, 150, 200, 300, 500, 700, 1000, 2000, 3000, 5000)


def sweep_position_gain_robust(values=FIG7_GAINS, offsets: np.ndarray | None = None, progress=None) -> RobustSweep:
    """Fig. 7: position gain 10-5000 A/m, b from eq. (29) (critical damping without acceleration feedback, used
    also with it, as Fig. 5's b = 14.95), ball 1e4 N/m, 1 N s/m; at each start of :func:`start_offsets`, the
    first-impact peaks and touch-down speeds with and without acceleration feedback, paired on the same start."""
    params = GripperParams()
    offs = start_offsets() if offsets is None else np.asarray(offsets, dtype=float)
    xs = np.asarray(values, dtype=float)
    shape = (len(xs), len(offs))
    w, a, vw, va = np.empty(shape), np.empty(shape), np.empty(shape), np.empty(shape)
    it = progress(list(range(len(xs))), desc="fig7 starts") if progress else range(len(xs))
    for i in it:
        c = float(xs[i])
        g = Gains(b=critical_velocity_gain(c, params), c=c)
        dur = _closing_time(c, params)
        for j, (o1, o2) in enumerate(offs):
            start = (-FULLY_OPEN + o1, FULLY_OPEN - o2)
            w[i, j], vw[i, j] = first_contact(g, PAPER_BALL, dur, params, start)
            a[i, j], va[i, j] = first_contact(g.replace(a=PAPER_A), PAPER_BALL, dur, params, start)
    return RobustSweep("fig7", "Fig. 7: peak impact force ratio vs position gain, over start perturbations",
                       "position gain c [A/m]", xs, offs, w, a, vw, va,
                       f"b from eq. (29) in both runs; ball 1e4 N/m, 1 N s/m; nominal start + {len(offs) - 1} "
                       f"starts within +-{START_SPREAD * 1e3:g} mm (seed {START_SEED})")


# ----------------------------------------------------------------------------------------------------------
# Sampling study (Sec. IV: zero-order hold motor drivers, "at least 5000 samples per second")
# ----------------------------------------------------------------------------------------------------------

SAMPLE_RATES = (1000.0, 2000.0, 2500.0, 5000.0, 10000.0, 20000.0, 50000.0)
#: Integration step of the sampling study [s]: every rate above divides 1/step (100 kHz) exactly.
SAMPLING_STEP = 1e-5


@dataclass
class SamplingStudy:
    rates: np.ndarray
    first_impact: np.ndarray  #: first-impact peak [N] at each rate
    ripple: np.ndarray  #: static-grip force ripple (std over the last 50 ms) [N]
    analog_first_impact: float
    analog_ripple: float
    static_grip: float  #: analog static grip [N]
    notes: str = ""

    @property
    def impact_change(self) -> np.ndarray:
        return self.first_impact / self.analog_first_impact - 1.0

    @property
    def relative_ripple(self) -> np.ndarray:
        return self.ripple / self.static_grip


def sampling_study(rates=SAMPLE_RATES, gains: Gains = Gains(a=PAPER_A, b=PAPER_B, c=PAPER_C),
                   duration: float = FIGURE_DURATION, progress=None) -> SamplingStudy:
    """Fig. 5b's closure with the driver commands sampled and held at each rate (``control_sample_rate``),
    against the analog run: first-impact peak and static-grip ripple."""
    base = GripperParams()
    ref = simulate(duration, gains, PAPER_BALL, (0.0, 0.0), base, step=SAMPLING_STEP)
    fi0 = first_impact(ref.time, ref.contact_force).peak
    fis, rip = [], []
    for r in (progress(rates, desc="sampling") if progress else rates):
        tr = simulate(duration, gains, PAPER_BALL, (0.0, 0.0), base.replace(control_sample_rate=float(r)),
                      step=SAMPLING_STEP)
        fis.append(first_impact(tr.time, tr.contact_force).peak)
        rip.append(grip_ripple(tr))
    return SamplingStudy(np.asarray(rates, float), np.array(fis), np.array(rip), fi0, grip_ripple(ref),
                         static_grip(ref), notes="Fig. 5b gains (a = -0.11), ZOH on the current commands")


def required_sample_rate(study: SamplingStudy, impact_tolerance: float = 0.10,
                         ripple_tolerance: float = 0.05) -> float:
    """Lowest rate from which on (all higher rates too) the first impact is within ``impact_tolerance`` of the
    analog run and the static-grip ripple below ``ripple_tolerance`` of the grip (inf if none)."""
    ok = (np.abs(study.impact_change) <= impact_tolerance) & (study.relative_ripple <= ripple_tolerance)
    order = np.argsort(study.rates)
    rates, ok = study.rates[order], ok[order]
    for i in range(len(rates)):
        if ok[i:].all():
            return float(rates[i])
    return math.inf


# ----------------------------------------------------------------------------------------------------------
# Section V with the measured masses
# ----------------------------------------------------------------------------------------------------------

#: Sec. V: k = 3900 N/m, m1 = 33.12 g (the finger), omega1 = 154.2, omega2 = 172.6 rad/s, m2 = 131 g.
SEC5_STIFFNESS = 3900.0
SEC5_FINGER = 0.03312
#: Sec. V step tests: small underdamped steps (no saturation): 3 mm from 2 cm open.
SEC5_START = 0.02
SEC5_STEP = 0.003


def measured_mass_params(**changes) -> GripperParams:
    """Appendix B's model with Sec. V's measured masses (from :meth:`GripperParams.hardware`: finger + slide
    137 g, motor + gear 1.77e-6 kg m^2) and its 100 us differentiators, other hardware effects off."""
    hw = GripperParams.hardware()
    return GripperParams(finger_mass=hw.finger_mass, armature_inertia=hw.armature_inertia,
                         differentiator_tau=hw.differentiator_tau).replace(**changes)


def step_resonance(params: GripperParams, stiffness: float = SEC5_STIFFNESS, a: float = 0.0,
                   damping_fraction: float = 0.0, duration: float = 0.1, seed: int = 0) -> tuple[float, float]:
    """(omega_n, sigma) of the right finger's underdamped step response (Sec. V, Fig. 11) at position gain
    c = stiffness / (Km/rg), velocity gain ``damping_fraction`` x eq. (29), acceleration gain ``a``."""
    c = stiffness / params.force_per_amp
    b = damping_fraction * critical_velocity_gain(c, params)
    target = SEC5_START - SEC5_STEP
    traj = simulate(duration, Gains(a=a, b=b, c=c), None, (-target, target), params,
                    initial=(-SEC5_START, SEC5_START), seed=seed)
    return resonance(traj.time, traj.finger_position[:, 1], target)


def acceleration_gain_for_mass_ratio(ratio: float, params: GripperParams) -> float:
    """a [A s^2/m] that leaves ``ratio`` of the moving mass: (M + m/rg^2 + a Km/rg) = ratio (M + m/rg^2)
    (Sec. II (17), mass M + a Kt); Sec. V (28) measures ratio = omega1^2/omega2^2."""
    return -(1.0 - ratio) * params.effective_mass / params.force_per_amp


@dataclass
class AccelerationStudy:
    mass_ratio: np.ndarray  #: nominal mass ratio of each a (eq. 28)
    a: np.ndarray
    frequency_ratio: np.ndarray  #: omega_n(a)/omega_n(0), noiseless measured-mass model, lightly damped step
    decay: np.ndarray  #: sigma(a) of the same step [1/s]; <= 0: unstable
    chatter: np.ndarray  #: gear-face switches while holding still, hardware preset with sensor noise
    snr_db: float
    notes: str = ""

    def noise_limited_ratio(self) -> float:
        """Smallest mass ratio reached without gear chatter at rest (all larger ratios chatter-free too)."""
        order = np.argsort(-self.mass_ratio)
        ok = self.chatter[order] == 0
        last = 1.0
        for r, good in zip(self.mass_ratio[order], ok, strict=False):
            if not good:
                break
            last = float(r)
        return last

    def ideal_limit_ratio(self) -> float:
        """Smallest mass ratio whose (noiseless) step response still decays (sigma > 0)."""
        order = np.argsort(-self.mass_ratio)
        last = 1.0
        for r, s in zip(self.mass_ratio[order], self.decay[order], strict=False):
            if not s > 0:
                break
            last = float(r)
        return last


#: Chatter test: hold the finger still for this long under sensor noise, with the lower velocity gain that
#: "move finger" leaves after 50 ms (b/4 of critical; Sec. V).
CHATTER_HOLD = 0.1
CHATTER_DAMPING_FRACTION = 0.25
STEP_DAMPING_FRACTION = 0.15


def acceleration_study(mass_ratios=(1.0, 0.9, 0.8, 0.7, 0.64, 0.6, 0.55, 0.5, 0.4, 0.3, 0.2),
                       snr_db: float = 90.0, seed: int = 0, progress=None) -> AccelerationStudy:
    """Sec. V (28): resonance rise from acceleration feedback, and the gain sensor noise allows.

    For each mass ratio r (a from :func:`acceleration_gain_for_mass_ratio`): the resonance of a lightly damped
    3 mm step (0.15 x critical b) in the noiseless measured-mass model, and the gear-face switches of the full
    :meth:`GripperParams.hardware` preset (sensor noise ``snr_db``, friction, detent, quantization) holding
    still at k = 3900 N/m. "Stable operation" (Sec. II: the trimmer "set as high as possible consistent with
    stable operation") is read as: no gear chatter at rest (Sec. V: noise "high enough to cause gear chatter")."""
    ideal = measured_mass_params()
    hw = GripperParams.hardware(sensor_snr_db=snr_db)
    rs = np.asarray(mass_ratios, dtype=float)
    a_s = np.array([acceleration_gain_for_mass_ratio(r, ideal) for r in rs])
    w0, _ = step_resonance(ideal, damping_fraction=STEP_DAMPING_FRACTION)
    fr, dec, ch = np.empty(len(rs)), np.empty(len(rs)), np.empty(len(rs))
    c = SEC5_STIFFNESS / hw.force_per_amp
    b_hold = CHATTER_DAMPING_FRACTION * critical_velocity_gain(c, hw)
    it = progress(list(range(len(rs))), desc="accel. feedback") if progress else range(len(rs))
    for i in it:
        try:
            w, s = step_resonance(ideal, a=float(a_s[i]), damping_fraction=STEP_DAMPING_FRACTION)
        except (ValueError, RuntimeError):
            w, s = math.nan, -math.inf
        fr[i], dec[i] = w / w0, s
        x = SEC5_START - SEC5_STEP
        traj = simulate(CHATTER_HOLD, Gains(a=float(a_s[i]), b=b_hold, c=c), None, (-x, x), hw, initial=(-x, x),
                        seed=seed, on_divergence="flag")
        ch[i] = np.inf if traj.diverged else float(traj.gear_face_switches.sum())
    return AccelerationStudy(rs, a_s, fr, dec, ch, snr_db,
                             notes="chatter = gear-face switches in 0.1 s at rest, b = 0.25 x critical")


def high_gain_settling(c: float = 2000.0, step: float = 0.01, band: float = 0.02, seed: int = 0,
                       params: GripperParams | None = None) -> float:
    """Sec. V: "settling times of 30 ms ... for high-position feedback gains": the right finger's 2 % settling
    time [s] of a critically damped (eq. 29) ``step`` at position gain ``c`` on the hardware preset."""
    p = GripperParams.hardware() if params is None else params
    start = 0.015
    traj = simulate(0.1, Gains(b=critical_velocity_gain(c, p), c=c), None, (-(start - step), start - step), p,
                    initial=(-start, start), seed=seed)
    return settle_time(traj.time, traj.finger_position[:, 1], start - step, band * step)


def stiffness_steps(params: GripperParams | None = None) -> np.ndarray:
    """Servo stiffnesses [N/m] reachable with the 8-bit position-gain MDAC (Sec. II): every level of
    ``Gains.quantized`` times Km/rg (Sec. II (17): spring c Kt)."""
    p = GripperParams.hardware() if params is None else params
    cs = np.linspace(0.0, p.max_position_gain, 2**max(p.gain_bits, 1))
    return np.array([Gains(c=float(c)).quantized(p).c for c in cs]) * p.force_per_amp


def measured_static_stiffness(c: float, params: GripperParams | None = None, duration: float = 0.3) -> float:
    """Static servo stiffness [N/m] measured in simulation: fingers closing on a stiff centred ball (1e6 N/m,
    r = 1 cm, well damped); grip force divided by the distance from the command (0) to the finger. Gains go
    through the MDAC quantization of ``params``."""
    p = (GripperParams.hardware(sensor_snr_db=math.inf, static_friction=0.0, detent_force=0.0, command_bits=0)
         if params is None else params)
    ball = Ball(radius=0.01, mass=0.5, stiffness=1e6, damping=200.0, position=0.0)
    traj = simulate(duration, Gains(b=critical_velocity_gain(c, p), c=c), ball, (0.0, 0.0), p)
    m = traj.time >= duration - 0.02
    force = traj.contact_force[m, 1].mean()
    return float(force / traj.finger_position[m, 1].mean())


# ----------------------------------------------------------------------------------------------------------
# Plots (matplotlib, Agg): one page per run as the paper's Sec. IV figures
# ----------------------------------------------------------------------------------------------------------

def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_page(traj: Trajectory, title: str, path, notes: str = "") -> None:
    """A paper-style page (Sec. IV: "all displayed on a single page"): finger and ball positions, motor
    voltages, motor currents, contact forces, and the log errors of the right finger's velocity and
    acceleration estimates (as Fig. 10)."""
    plt = _pyplot()
    t = traj.time * 1e3
    fig, ax = plt.subplots(5, 1, figsize=(8.27, 11.0), sharex=True)
    ax[0].plot(t, traj.finger_position[:, 0] * 1e3, label="left finger")
    ax[0].plot(t, traj.finger_position[:, 1] * 1e3, label="right finger")
    if traj.ball is not None:
        ax[0].plot(t, traj.ball_position * 1e3, label="ball", color="k", lw=0.8)
    ax[0].plot(t, traj.reference[:, 0] * 1e3, "C0:", lw=0.8)
    ax[0].plot(t, traj.reference[:, 1] * 1e3, "C1:", lw=0.8)
    ax[0].set_ylabel("position [mm]")
    for s, name in enumerate(("left", "right")):
        ax[1].plot(t, traj.motor_voltage[:, s], lw=0.8, label=name)
        ax[2].plot(t, traj.motor_current[:, s], lw=0.8, label=name)
        ax[3].plot(t, traj.contact_force[:, s], lw=0.8, label=f"{name} finger on ball")
    ax[1].set_ylabel("motor voltage [V]")
    ax[2].set_ylabel("motor current [A]")
    ax[3].set_ylabel("contact force [N]")
    ev, ea = differentiator_errors(traj, 1)
    ax[4].semilogy(t, np.maximum(ev, 1e-8), lw=0.8, label="velocity estimate")
    ax[4].semilogy(t, np.maximum(ea, 1e-8), lw=0.8, label="acceleration estimate")
    ax[4].set_ylabel("rel. error (right)")
    ax[4].set_xlabel("time [ms]")
    for a in ax:
        a.grid(True, lw=0.3)
        a.legend(fontsize=7, loc="upper right")
    fig.suptitle(title + ("\n" + notes if notes else ""), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sweep(sweep: Sweep, path) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.semilogx(sweep.x, sweep.ratio, "o-")
    ax.set_xlabel(sweep.xlabel)
    ax.set_ylabel("first-impact peak ratio (a = -0.11 / a = 0)")
    ax.set_ylim(0.0, 1.1)
    ax.grid(True, which="both", lw=0.3)
    ax.set_title(sweep.title + "\n" + sweep.notes, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_robust_sweep(sweep: RobustSweep, path) -> None:
    """Fig. 7 with its robustness: mean ratio with the min-max band over the starts and the nominal start;
    below, the touch-down speeds with and without acceleration feedback (means over the starts)."""
    plt = _pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(6.5, 7), sharex=True)
    r = sweep.ratio
    ax[0].fill_between(sweep.x, r.min(axis=1), r.max(axis=1), color="C0", alpha=0.25, label="min-max over starts")
    ax[0].semilogx(sweep.x, sweep.mean_ratio, "o-", color="C0", label="mean over starts")
    ax[0].semilogx(sweep.x, r[:, 0], "x:", color="k", lw=0.8, label="nominal start")
    ax[0].axvspan(50, 200, color="g", alpha=0.1, label="paper: best 50-200 A/m")
    ax[0].set_ylabel("first-impact peak ratio (a = -0.11 / a = 0)")
    ax[0].set_ylim(0.0, 1.1)
    ax[0].legend(fontsize=7)
    ax[1].semilogx(sweep.x, sweep.touchdown_without.mean(axis=1), "o-", label="a = 0")
    ax[1].semilogx(sweep.x, sweep.touchdown_with.mean(axis=1), "s-", label=f"a = {PAPER_A}")
    ax[1].set_ylabel("touch-down speed [m/s]")
    ax[1].set_xlabel(sweep.xlabel)
    ax[1].legend(fontsize=7)
    for a in ax:
        a.grid(True, which="both", lw=0.3)
    fig.suptitle(sweep.title + "\n" + sweep.notes, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sampling(study: SamplingStudy, path) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(6.5, 6), sharex=True)
    ax[0].semilogx(study.rates, 100 * study.impact_change, "o-")
    ax[0].set_ylabel("first impact vs analog [%]")
    ax[1].semilogx(study.rates, 100 * study.relative_ripple, "o-", label="sampled")
    ax[1].axhline(100 * study.analog_ripple / study.static_grip, color="k", ls=":", label="analog")
    ax[1].set_ylabel("grip ripple / grip [%]")
    ax[1].set_xlabel("control sample rate [Hz]")
    for a in ax:
        a.grid(True, which="both", lw=0.3)
    ax[1].legend(fontsize=8)
    fig.suptitle("Sampling study (Sec. IV): Fig. 5b with zero-order-hold drivers", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_acceleration_study(study: AccelerationStudy, path) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(6.5, 6), sharex=True)
    r = study.mass_ratio
    ax[0].plot(r, study.frequency_ratio, "o-", label="simulated (noiseless)")
    ax[0].plot(r, 1 / np.sqrt(r), "k:", label="1/sqrt(mass ratio), eq. (28)")
    ax[0].axvline(0.64, color="r", lw=0.8, label="paper: 0.64")
    ax[0].set_ylabel("omega(a) / omega(0)")
    ax[0].legend(fontsize=8)
    ax[1].semilogy(r, np.maximum(study.chatter, 0.5), "o-")
    ax[1].set_ylabel(f"gear-face switches in {CHATTER_HOLD:g} s at rest\n({study.snr_db:g} dB; 0 drawn at 0.5)")
    ax[1].set_xlabel("effective mass ratio")
    for a in ax:
        a.grid(True, lw=0.3)
    ax[1].invert_xaxis()
    fig.suptitle("Sec. V: acceleration feedback, measured masses", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
