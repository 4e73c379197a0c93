"""The claims of Brown (1985) checked on the simulator: one function per claim, each returning a
:class:`ClaimRow`.

``eval/reproduce_brown1985.py`` writes the table from :data:`CLAIMS`; ``tests/test_brown1985_reproduction.py``
parametrizes over the same tuple and asserts each row's verdict (the known non-reproductions as strict
xfails, with the reason given here in ``Claim.xfail``). :class:`~impedance_envs.claims.Claim`, the rows, the
summary and the table writer are those of :mod:`impedance_envs.claims`, shared with the RCC. The experiments
are those of :mod:`impedance_envs.gripper.figures`; each is computed once per process (``functools.cache``)
and shared by the rows that read it.

Row fields (:class:`impedance_envs.claims.ClaimRow`, shared with the RCC's table): the claim, the paper's
value (its words and section), the simulated value, the tolerance with where it comes from (the paper's own
precision -- a value read off a printed figure, a number printed to one significant figure, a word such as
"several" -- or the model's sensitivity; each row says which), the verdict, and the kind:
``"reproduced"`` when the simulated value emerges from simulating the paper's hardware, ``"design input"``
when it restates an input of the model (arithmetic on the paper's constants, or a setting chosen to match the
paper); design-input rows are shown but not counted as reproductions.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from impedance_envs.claims import DESIGN_INPUT, REPRODUCED, Claim, ClaimRow, claims_by_id
from impedance_envs.gripper import figures as F
from impedance_envs.gripper.metrics import first_impact, settle_time
from impedance_envs.gripper.params import TRAVEL, Gains, GripperParams, critical_velocity_gain


# ----------------------------------------------------------------------------------------------------------
# Shared computations (once per process)
# ----------------------------------------------------------------------------------------------------------

RUNS = F.paper_runs()
#: Fine grids of the sweeps (the same in the table and the tests).
FIG6A_STIFFNESS = tuple(np.logspace(2, 6, 17))
FIG6B_DAMPING = tuple(np.logspace(-2, 4, 13))
FIG7_GAINS = F.FIG7_GAINS
SEC5_RATIOS = (1.0, 0.9, 0.8, 0.7, 0.64, 0.6, 0.55, 0.5, 0.45, 0.4, 0.35, 0.3, 0.25, 0.2, 0.15)
#: Sec. V "high-position feedback gains": the gain of the settling row (the paper gives none).
SETTLING_GAIN = 2000.0


@functools.cache
def traj(key: str):
    """The trajectory of a single-run figure of :func:`figures.paper_runs` (and ``fig9_10us``: Fig. 9 with
    10 us differentiators, the reference of Fig. 10's comparison)."""
    if key == "fig9_10us":
        r = RUNS["fig9"]
        return F.FigureRun(key, "", r.gains, r.ball, r.reference, r.params.replace(differentiator_tau=1e-5)).simulate()
    return RUNS[key].simulate()


@functools.cache
def sweep_6a() -> F.Sweep:
    return F.sweep_ball_stiffness(np.array(FIG6A_STIFFNESS))


@functools.cache
def sweep_6b() -> F.Sweep:
    return F.sweep_ball_damping(np.array(FIG6B_DAMPING))


@functools.cache
def sweep_7() -> F.RobustSweep:
    return F.sweep_position_gain_robust(FIG7_GAINS)


@functools.cache
def sampling() -> F.SamplingStudy:
    return F.sampling_study(F.SAMPLE_RATES)


@functools.cache
def acceleration() -> F.AccelerationStudy:
    return F.acceleration_study(SEC5_RATIOS)


@functools.cache
def sec5_resonances() -> tuple[float, float]:
    mm = F.measured_mass_params()
    w1, _ = F.step_resonance(mm)
    w2, _ = F.step_resonance(mm.replace(finger_mass=mm.finger_mass - F.SEC5_FINGER))
    return w1, w2


def _fig5():
    a, b = traj("fig5a"), traj("fig5b")
    return first_impact(a.time, a.contact_force), first_impact(b.time, b.contact_force)


def _half_benefit(r_end: float, r_best: float) -> bool:
    """The paper's "only slightly reduced" / "adversely influence" / "loses effect" at the end of a sweep,
    read as: at least half of the best reduction (1 - r_best) lost there."""
    return (1.0 - r_end) <= 0.5 * (1.0 - r_best)


WORDS = "paper's words only (no printed value)"

# ----------------------------------------------------------------------------------------------------------
# Fig. 4 (backlash H = 1 mm)
# ----------------------------------------------------------------------------------------------------------


def _fig4a_first_swing():
    """(first-swing mask, saturated mask, last saturated index, right-finger current) of Fig. 4a: the swing
    lasts from the step to the finger's first zero crossing."""
    tr = traj("fig4a")
    v, i = tr.motor_voltage[:, 1], tr.motor_current[:, 1]  # right finger: closes toward -x
    first = tr.time < tr.time[np.flatnonzero(tr.finger_position[:, 1] <= 0.0)[0]]
    sat = first & (np.abs(v) >= tr.params.voltage_limit - 1e-6)
    return first, sat, int(np.flatnonzero(sat)[-1]), i


def claim_fig4a_saturation() -> ClaimRow:
    first, sat, _, _ = _fig4a_first_swing()
    frac = float(sat.sum() / first.sum())
    return ClaimRow("driver voltage saturated at the start of the swing (fraction of the first swing at the "
                    "50 V limit)", "'initially the voltage is saturated at -50 volts'", f"{frac:.2f}",
                    "> 0: the limit (50 V) is an input; only that it is reached is a result", frac > 0,
                    DESIGN_INPUT, "Sec. IV, Fig. 4a")


def claim_fig4a_current_peak() -> ClaimRow:
    _, _, end, i = _fig4a_first_swing()
    peak = float(np.abs(i[:end + 1]).max())
    return ClaimRow("current goes to nearly the 8 A driver limit [A]", "'nearly -8 amps'", f"{peak:.3f}",
                    "7.5-8.0 A: 'nearly' 8; the 8 A clip is an input", 7.5 <= peak <= 8.0 + 1e-9, DESIGN_INPUT,
                    "Sec. IV, Fig. 4a")


def claim_fig4a_back_emf() -> ClaimRow:
    _, _, end, i = _fig4a_first_swing()
    r = float(abs(i[end]) / np.abs(i[:end + 1]).max())
    return ClaimRow("then the current decreases with back-EMF while V stays saturated (|I| at end of saturation "
                    "/ peak)", "'but then decreases'", f"{r:.3f}",
                    f"< 0.9: {WORDS}; a decrease read as >= 10 % of the peak", r < 0.9, REPRODUCED,
                    "Sec. IV, Fig. 4a")


def claim_fig4a_underdamped() -> ClaimRow:
    over = float(-traj("fig4a").finger_position[:, 1].min() / F.FULLY_OPEN)
    return ClaimRow("position feedback alone: overshoot / step", "'obviously inadequate'", f"{over:.3f}",
                    f"> 0.5: {WORDS}; an overshoot of more than half the step", over > 0.5, REPRODUCED,
                    "Sec. IV, Fig. 4a")


def claim_fig4b_overshoot() -> ClaimRow:
    over = float(-traj("fig4b").finger_position[:, 1].min() / F.FULLY_OPEN)
    return ClaimRow("velocity feedback: slight overshoot / step",
                    "'a very slight amount of overshoot (a few percent)'", f"{100 * over:.2f} %",
                    f"1-5 %: 'a few percent'; b = {F.FIG4B_DAMPING_FRACTION} x critical was chosen for it (the "
                    "paper gives no gains for Fig. 4)", 0.01 <= over <= 0.05, DESIGN_INPUT, "Sec. IV, Fig. 4b")


def _fig4b_settled():
    tr = traj("fig4b")
    ts = settle_time(tr.time, tr.finger_position[:, 1], 0.0, 0.02 * F.FULLY_OPEN)
    return tr, ts


def claim_fig4b_face_switching() -> ClaimRow:
    tr, ts = _fig4b_settled()
    n = int((F.gear_face_switch_times(tr, 1) > ts).sum())
    return ClaimRow("after settling (2 %) the gear keeps switching faces: switches in the rest of the 0.25 s",
                    "'the gear must continually switch faces'", str(n),
                    f">= 3: {WORDS}; 'continually' read as several switches", n >= 3, REPRODUCED,
                    "Sec. IV, Fig. 4b")


def claim_fig4b_current_ripple() -> ClaimRow:
    tr, ts = _fig4b_settled()
    rip = float(tr.motor_current[tr.time >= ts, 1].std())
    return ClaimRow("... with a small oscillation of the drive current (std after settling) [A]",
                    "'a small oscillation in the drive current'", f"{rip:.3f}",
                    f"5 mA-0.5 A: {WORDS}; visible, yet small next to the 8 A swing", 0.005 <= rip <= 0.5,
                    REPRODUCED, "Sec. IV, Fig. 4b")


# ----------------------------------------------------------------------------------------------------------
# Fig. 5
# ----------------------------------------------------------------------------------------------------------

FIG5_XFAIL = ("the model's first impact is 36.8 N -> 24.8 N (cut 33 %), the paper's 50 -> 20 N (60 %): the peak "
              "without acceleration feedback is 26 % low and the cut about half the paper's; not traced to a cause")


def claim_fig5a_several() -> ClaimRow:
    tr = traj("fig5a")
    r = float(tr.contact_force.max() / F.static_grip(tr))
    return ClaimRow("peak impact / final static grip", "'several times the magnitude of the final static "
                    "gripping force'", f"{r:.2f}", ">= 2: 'several'", r >= 2.0, REPRODUCED, "Sec. IV, Fig. 5a")


def claim_fig5a_peak() -> ClaimRow:
    fa, _ = _fig5()
    return ClaimRow("first impact peak without acceleration feedback [N]", "'from 50N'", f"{fa.peak:.1f}",
                    "+-10 %: value printed in the text, read off the Fig. 5a plot", abs(fa.peak / 50 - 1) <= 0.10,
                    REPRODUCED, "Sec. IV, Fig. 5")


def claim_fig5b_peak() -> ClaimRow:
    _, fb = _fig5()
    return ClaimRow("first impact peak with a = -0.11 [N]", "'to about 20N'", f"{fb.peak:.1f}",
                    "+-15 %: 'about 20' read off the Fig. 5b plot", abs(fb.peak / 20 - 1) <= 0.15, REPRODUCED,
                    "Sec. IV, Fig. 5")


def claim_fig5_cut() -> ClaimRow:
    fa, fb = _fig5()
    cut = 1 - fb.peak / fa.peak
    return ClaimRow("acceleration feedback cuts the first impact by (1 - with/without)",
                    "50 -> 20 N (60 %); 'under good conditions ... by almost 50 percent'",
                    f"{100 * cut:.1f} % ({fa.peak:.1f} -> {fb.peak:.1f} N)",
                    "45-65 %: the paper's two statements (the text's 'almost 50 %' and Fig. 5's 60 %), +-5 % for "
                    "reading the plot", 0.45 <= cut <= 0.65, REPRODUCED, "Sec. IV, Fig. 5")


def claim_fig5_ball_settles_faster() -> ClaimRow:
    a, b = traj("fig5a"), traj("fig5b")
    band = 2e-4  # 0.2 mm, 2 % of the ball's 1 cm offset
    ta = settle_time(a.time, a.ball_position, a.ball_position[-1], band)
    tb = settle_time(b.time, b.ball_position, b.ball_position[-1], band)
    return ClaimRow("ball position settles (0.2 mm) faster with acceleration feedback: with / without",
                    "'stabilizes the ball position much more rapidly'", f"{tb / ta:.2f} ({ta:.3f} -> {tb:.3f} s)",
                    f"<= 0.8: {WORDS}; 'much more rapidly' read as >= 20 % faster", tb <= 0.8 * ta, REPRODUCED,
                    "Sec. IV, Fig. 5")


def claim_effective_mass() -> ClaimRow:
    p = GripperParams()
    left = (p.effective_mass + F.PAPER_A * p.force_per_amp) / p.effective_mass
    return ClaimRow("effective mass left by a = -0.11: (M + m/rg^2 + a Km/rg) / (M + m/rg^2), Sec. II (17) with "
                    "App. B's constants", "'about 10 percent' (Fig. 5), 'about 5 percent' (Fig. 6a)",
                    f"{100 * left:.2f} %", "4-12 %: the paper's two statements, 'about' read as +-20 %",
                    0.04 <= left <= 0.12, DESIGN_INPUT, "Secs. II, IV")


# ----------------------------------------------------------------------------------------------------------
# Figs. 6a, 6b, 7
# ----------------------------------------------------------------------------------------------------------

def claim_fig6a_minimum() -> ClaimRow:
    s = sweep_6a()
    i = int(np.argmin(s.ratio))
    return ClaimRow("ratio smallest at moderate stiffness: stiffness of the minimum [N/m]",
                    "'substantial at moderate stiffness (10^4 N/m) but only over a narrow range'",
                    f"{s.x[i]:.3g} (ratio {s.ratio[i]:.3f})",
                    "3e3-3e4 N/m: half a decade either side of the printed 1e4 (grid: quarter decades)",
                    3e3 <= s.x[i] <= 3e4, REPRODUCED, "Sec. IV, Fig. 6a")


def claim_fig6a_ends() -> ClaimRow:
    r = sweep_6a().ratio
    ok = _half_benefit(r[0], r.min()) and _half_benefit(r[-1], r.min())
    return ClaimRow("only slightly reduced at 1e2 and 1e6 N/m (ratios at the ends; min)",
                    "'only slightly reduced for very large or very small stiffnesses'",
                    f"{r[0]:.3f}, {r[-1]:.3f} (min {r.min():.3f})",
                    f"{WORDS}; 'slightly': each end keeps at most half the minimum's reduction", ok, REPRODUCED,
                    "Sec. IV, Fig. 6a")


def _fig6b():
    s = sweep_6b()
    r1 = float(s.ratio[np.isclose(s.x, 1.0)][0])
    return s, r1


def claim_fig6b_flat() -> ClaimRow:
    s, r1 = _fig6b()
    spread = float(np.ptp(s.ratio[s.x <= 10.0]))
    return ClaimRow("damping has little effect up to ~10 N s/m (ratio spread over 0.01-10 N s/m)",
                    "'little effect on the impact ratio until it exceeds about 10 N-s/m'", f"{spread:.3f}",
                    f"<= a fifth of the benefit at 1 N s/m (0.2 x {1 - r1:.3f}): {WORDS}",
                    spread <= 0.2 * (1 - r1), REPRODUCED, "Sec. IV, Fig. 6b")


def claim_fig6b_rises() -> ClaimRow:
    s, r1 = _fig6b()
    hi = float(s.ratio[s.x >= 100.0].min())
    return ClaimRow("above ~10 N s/m acceleration feedback loses effect (smallest ratio at >= 100 N s/m; at 1)",
                    "'After this point ... electrical damping predominates'", f"{hi:.3f} (at 1: {r1:.3f})",
                    f"{WORDS}; at least half the benefit at 1 N s/m lost", _half_benefit(hi, r1), REPRODUCED,
                    "Sec. IV, Fig. 6b")


@functools.cache
def fig6b_touchdown_ratio() -> float:
    """Touch-down speed with / without acceleration feedback on the most damped ball of Fig. 6b."""
    s = sweep_6b()
    g = F.Gains(b=F.PAPER_B, c=F.PAPER_C)
    ball = dataclasses.replace(F.PAPER_BALL, damping=float(s.x[-1]))
    v0 = F.first_contact(g, ball, 0.08)[1]
    return F.first_contact(g.replace(a=F.PAPER_A), ball, 0.08)[1] / v0


def claim_fig6b_ineffective() -> ClaimRow:
    s, _ = _fig6b()
    r = float(s.ratio[-1])
    return ClaimRow("'totally ineffective' at very large damping (ratio at 1e4 N s/m)",
                    "'At very large damping values the acceleration feedback becomes totally ineffective'",
                    f"{r:.3f} (touch-down speed ratio {fig6b_touchdown_ratio():.3f})",
                    ">= 0.95: 'totally' (the ratio is converged to 1e-3 in the step, figures.SWEEP_STEP)",
                    r >= 0.95, REPRODUCED, "Sec. IV, Fig. 6b")


FIG7_XFAIL = ("below 300 A/m the mean ratio is jagged in c, rising and falling with the touch-down speed ratio, "
              "while its spread over the start perturbations stays small (table: std per gain): the smallest mean "
              "ratio falls at 30 A/m and the 10 A/m end keeps most of the benefit; the paper's 50-200 A/m optimum "
              "and its low-gain loss are not reproduced")


def _fig7_text(s: F.RobustSweep, i: int) -> str:
    return (f"c = {s.x[i]:g}: mean {s.mean_ratio[i]:.3f} +- {s.spread[i]:.3f} (nominal start {s.ratio[i, 0]:.3f}); "
            f"touch-down {s.touchdown_without[i].mean():.3f} / {s.touchdown_with[i].mean():.3f} m/s "
            f"(a = 0 / -0.11)")


def claim_fig7_best() -> ClaimRow:
    s = sweep_7()
    i = s.best()
    return ClaimRow(f"gain with the smallest first-impact ratio, averaged over {len(s.offsets)} starts (nominal + "
                    f"{len(s.offsets) - 1} within +-{F.START_SPREAD * 1e3:g} mm) [A/m]",
                    "'Position feedback gains in the range of 50 to 200 A/m have the greatest effect'",
                    _fig7_text(s, i), "50-200 A/m: the paper's range, on our grid (10-5000 A/m, 15 gains)",
                    50 <= s.x[i] <= 200, REPRODUCED, "Sec. IV, Fig. 7")


def claim_fig7_high_gain() -> ClaimRow:
    s = sweep_7()
    b = s.best()
    return ClaimRow("very high gains adverse: mean ratio at 5000 A/m against the best",
                    "'Both very low and very high gains appear to adversely influence the effectiveness'",
                    _fig7_text(s, -1) + f"; best {s.mean_ratio[b]:.3f}",
                    f"{WORDS}; 'adversely': at least half the best reduction lost",
                    _half_benefit(s.mean_ratio[-1], s.mean_ratio[b]), REPRODUCED, "Sec. IV, Fig. 7")


def claim_fig7_low_gain() -> ClaimRow:
    s = sweep_7()
    b = s.best()
    return ClaimRow("very low gains adverse: mean ratio at 10 A/m against the best",
                    "'Both very low and very high gains appear to adversely influence the effectiveness'",
                    _fig7_text(s, 0) + f"; best {s.mean_ratio[b]:.3f}",
                    f"{WORDS}; 'adversely': at least half the best reduction lost",
                    _half_benefit(s.mean_ratio[0], s.mean_ratio[b]), REPRODUCED, "Sec. IV, Fig. 7")


# ----------------------------------------------------------------------------------------------------------
# Figs. 8, 9, 10
# ----------------------------------------------------------------------------------------------------------

def claim_fig8() -> ClaimRow:
    tr = traj("fig8")
    r = float(tr.contact_force.max() / F.static_grip(tr))
    return ClaimRow("50 ms exponential inputs + acceleration feedback: peak contact force / static grip",
                    "'reduced to little more than the final static gripping force'", f"{r:.3f}",
                    "1.0-1.2: 'little more than', at most 20 % above", 1.0 <= r <= 1.2, REPRODUCED,
                    "Sec. IV, Fig. 8")


def _cm(t_from: float) -> float:
    return F.common_mode_residual(traj("fig9"), t_from) / F.common_mode_residual(traj("fig5a"), t_from)


def claim_fig9_after_100ms() -> ClaimRow:
    r = _cm(0.1)
    return ClaimRow("common-mode finger oscillation: RMS of (x1 + x2)/2 after 0.1 s, Fig. 9 / Fig. 5a",
                    "'almost entirely eliminated in Fig. 9'", f"{r:.3f}",
                    f"<= 0.5: {WORDS}, after the closing transient; e, f are our choice (figures.FIG9_E, FIG9_F)",
                    r <= 0.5, REPRODUCED, "Sec. IV, Fig. 9")


def claim_fig9_after_150ms() -> ClaimRow:
    r = _cm(0.15)
    return ClaimRow("... after 0.15 s", "'almost entirely eliminated'", f"{r:.3f}",
                    f"<= 0.25: {WORDS}; e, f are our choice", r <= 0.25, REPRODUCED, "Sec. IV, Fig. 9")


def claim_fig9_centred() -> ClaimRow:
    x = float(traj("fig9").ball_position[-1])
    return ClaimRow("the object is forced to the centre: final ball position [mm]",
                    "'The object is then forced to the center by the common-mode stiffness'", f"{x * 1e3:.3f}",
                    "|x| <= 0.1 mm: 1 % of the ball's 1 cm offset", abs(x) <= 1e-4, REPRODUCED, "Sec. IV, Fig. 9")


def claim_fig10_errors_100us() -> ClaimRow:
    ev, ea = F.typical_differentiator_error(traj("fig10_100us"))
    return ClaimRow("100 us poles: velocity / acceleration estimate errors (90th percentile over the run)",
                    "'typically no more than about 10 percent for circuit time constants of 100 us'",
                    f"{ev:.3f} / {ea:.3f}", "both <= 0.10: the printed bound", max(ev, ea) <= 0.10, REPRODUCED,
                    "Sec. IV, Fig. 10")


def claim_fig10_errors_10ms() -> ClaimRow:
    ev, ea = F.typical_differentiator_error(traj("fig10"))
    return ClaimRow("10 ms poles: velocity / acceleration estimate errors (90th percentile)",
                    "'The obvious distortion ... further indicated in the log error plots'", f"{ev:.3f} / {ea:.3f}",
                    f"both >= 0.3: {WORDS}; three times the 100 us bound", min(ev, ea) >= 0.3, REPRODUCED,
                    "Sec. IV, Fig. 10")


def _finger_difference(key: str) -> float:
    return float(np.abs(traj(key).finger_position - traj("fig9_10us").finger_position).max())


def claim_fig10_identical_100us() -> ClaimRow:
    d = _finger_difference("fig10_100us")
    return ClaimRow("100 us: max finger-position difference from 10 us poles [mm]",
                    "'virtually identical to responses obtained with smaller time constants'", f"{d * 1e3:.4f}",
                    "<= 0.1 mm: 1 % of the ball's 1 cm offset", d <= 1e-4, REPRODUCED, "Sec. IV, Fig. 10")


def claim_fig10_distorted_10ms() -> ClaimRow:
    d = _finger_difference("fig10")
    return ClaimRow("10 ms: max finger-position difference from 10 us poles [mm]",
                    "'obvious distortion of the mechanical response'", f"{d * 1e3:.2f}",
                    f">= 0.5 mm: {WORDS}; five times the 100 us bound", d >= 5e-4, REPRODUCED, "Sec. IV, Fig. 10")


# ----------------------------------------------------------------------------------------------------------
# Sampling study, Sec. V, Sec. II
# ----------------------------------------------------------------------------------------------------------

def claim_sampling_rate() -> ClaimRow:
    s = sampling()
    need = F.required_sample_rate(s)
    rates = ", ".join(f"{r / 1e3:g}" for r in s.rates)
    ch = ", ".join(f"{100 * c:+.0f}" for c in s.impact_change)
    return ClaimRow("zero-order-hold drivers: lowest rate with first impact within 10 % of analog and grip ripple "
                    "<= 5 % (criterion ours) [Hz]", "'A minimum sample rate of at least 5000 samples per second'",
                    f"{need:g} (rates {rates} kHz: impact {ch} %)",
                    "2.5 kHz < rate <= 5 kHz: 5 kHz suffices and half of it does not (a bound printed to one "
                    "significant figure; our grid has 2.5 and 5 kHz)", 2500 < need <= 5000, REPRODUCED, "Sec. IV")


SEC5_MASSES = ("masses of the model set from these frequencies (eqs. (26)-(27), GripperParams.hardware): "
               "the row checks the simulated resonance, not a prediction")


def claim_sec5_omega1() -> ClaimRow:
    w1, _ = sec5_resonances()
    return ClaimRow("k = 3900 N/m, measured masses: step-response resonance omega1 [rad/s]", "154.2", f"{w1:.1f}",
                    "+-1 %: driver and RC poles shift it by ~0.1 %; " + SEC5_MASSES, abs(w1 / 154.2 - 1) <= 0.01,
                    DESIGN_INPUT, "Sec. V")


def claim_sec5_omega2() -> ClaimRow:
    _, w2 = sec5_resonances()
    return ClaimRow("finger (33.12 g) removed: omega2 [rad/s]", "172.6", f"{w2:.1f}", "+-1 %; " + SEC5_MASSES,
                    abs(w2 / 172.6 - 1) <= 0.01, DESIGN_INPUT, "Sec. V")


def claim_sec5_eq27() -> ClaimRow:
    w1, w2 = sec5_resonances()
    k = F.spring_from_two_masses(F.SEC5_FINGER, w1, w2)
    m2 = k / w1**2 - F.SEC5_FINGER
    return ClaimRow("eqs. (27), (26) on the simulated omega1, omega2: k [N/m], m2 [g]", "3900, 131",
                    f"{k:.0f}, {m2 * 1e3:.1f}",
                    "+-5 %: (27) amplifies frequency errors ~10x (1/(1 - w1^2/w2^2) = 4.9, squared); " + SEC5_MASSES,
                    abs(k / 3900 - 1) <= 0.05 and abs(m2 / 0.131 - 1) <= 0.05, DESIGN_INPUT, "Sec. V")


def claim_sec5_frequency_rise() -> ClaimRow:
    s = acceleration()
    i = int(np.argmin(np.abs(s.mass_ratio - 0.64)))
    return ClaimRow("a set for a nominal mass ratio 0.64 (Sec. II (17)): simulated resonance omega(a)/omega(0) "
                    "(noiseless, 0.15 x critical b)", "'increased by about 20 percent' <-> (28) 0.64, i.e. 1.25",
                    f"{s.frequency_ratio[i]:.3f}",
                    "1.19-1.31 (+-5 % of 1.25): the paper's 'about 20 %' and its own (28) (25 %) differ by 5 %",
                    1.19 <= s.frequency_ratio[i] <= 1.31, REPRODUCED, "Sec. V (28)")


def claim_sec5_noise_limit() -> ClaimRow:
    s = acceleration()
    nl = s.noise_limited_ratio()
    return ClaimRow(f"noise limits the gain: smallest mass ratio without gear chatter at rest ({s.snr_db:g} dB "
                    "sensor noise, hardware preset)", "'effective mass change of ... 0.64' (measured, noise-limited)",
                    f"{nl:.2f}", "0.54-0.74: +-0.1, two steps of our grid (our chatter criterion, and s/n '> 90 dB' "
                    "is a bound)", abs(nl - 0.64) <= 0.1, REPRODUCED, "Sec. V (28)")


def claim_sec5_noiseless_limit() -> ClaimRow:
    s = acceleration()
    il, nl = s.ideal_limit_ratio(), s.noise_limited_ratio()
    red = 1 - il
    bound = ">= " if il == s.mass_ratio.min() else ""  # every ratio of the grid decays: a lower bound
    return ClaimRow("noiseless model: mass reduction at the stability limit (step response still decays)",
                    "'The simulation predicted a somewhat higher mass reduction (about 55 percent)'",
                    f"{bound}{100 * red:.0f} % (grid down to a ratio of {s.mass_ratio.min():g}; noise-limited: "
                    f"{100 * (1 - nl):.0f} %)",
                    "45-65 %: 'about 55', +-10 % (two grid steps), and above the noise-limited reduction",
                    0.45 <= red <= 0.65 and red > 1 - nl, REPRODUCED, "Sec. V")


def claim_sec5_settling() -> ClaimRow:
    p = GripperParams.hardware()
    ts = F.high_gain_settling(c=SETTLING_GAIN, params=p)
    return ClaimRow(f"2 % settling of a 1 cm critically damped step at c = {SETTLING_GAIN:g} A/m, hardware preset "
                    "[ms]", "'Typical step response settling times of 30 ms ... for high-position feedback gains'",
                    f"{ts * 1e3:.1f}",
                    "25-35 ms: 30 printed to one significant figure. Sensitivity: the paper gives no "
                    "gain; 34 / 25 / 22 / 19 ms at c = 1000 / 2000 / 3000 / 4177 A/m", 0.025 <= ts <= 0.035,
                    REPRODUCED, "Sec. V")


def claim_stiffness_range() -> ClaimRow:
    ks = F.stiffness_steps()
    dk = float(np.diff(ks).mean())
    return ClaimRow("8-bit MDAC stiffness: top level, step [N/m]", "'from zero to about 23,000 N/m in increments "
                    "of about 90 N/m'", f"{ks[-1]:.0f}, {dk:.1f}",
                    "+-1 %, 85-95 N/m: the top gain is set so that c Km/rg = 23,000 N/m (GripperParams.hardware)",
                    abs(ks[-1] / 23000 - 1) <= 0.01 and 85 <= dk <= 95, DESIGN_INPUT, "Sec. II")


def claim_static_stiffness() -> ClaimRow:
    p = GripperParams.hardware()
    dk = float(np.diff(F.stiffness_steps()).mean())
    k10 = F.measured_static_stiffness(10 * p.max_position_gain / 255)
    return ClaimRow("simulated static stiffness (grip / deflection) at MDAC level 10 [N/m]",
                    "'increments of about 90 N/m': 10 levels = 902", f"{k10:.1f}",
                    "+-1 %: at rest the servo force is c Km/rg times the deflection; friction and detent are off",
                    abs(k10 / (10 * dk) - 1) <= 0.01, REPRODUCED, "Sec. II")


def claim_dac_resolution() -> ClaimRow:
    lsb = TRAVEL / (2**GripperParams.hardware().command_bits - 1)
    return ClaimRow("10-bit command DAC over the travel: resolution [um]", "'about 40 um'", f"{lsb * 1e6:.1f}",
                    "+-10 %: 'about'; travel / 1023 is arithmetic on inputs", abs(lsb * 1e6 / 40 - 1) <= 0.1,
                    DESIGN_INPUT, "Sec. II")


def claim_spring_rate() -> ClaimRow:
    k = 500 * GripperParams().force_per_amp
    return ClaimRow("c = 500 A/m as a spring: c Km/rg [N/m]", "'about 2750 N/m'", f"{k:.0f}",
                    "+-1 %: 'about'; arithmetic on App. B's constants", abs(k / 2750 - 1) <= 0.01, DESIGN_INPUT,
                    "Sec. IV")


def claim_acceleration_gain_margin() -> ClaimRow:
    """Sec. II: the acceleration gain "is set as high as possible consistent with stable operation"; Sec. IV
    simulates a = -0.11. The critical a of the Fig. 5b static grip, from the linearised state equation
    (:func:`impedance_envs.gripper.linearize.critical_acceleration_gain`), should sit at the paper's value."""
    from impedance_envs.gripper.linearize import critical_acceleration_gain

    a_crit = critical_acceleration_gain(GripperParams(), Gains(b=F.PAPER_B, c=F.PAPER_C), F.PAPER_BALL)
    margin = a_crit / F.PAPER_A - 1.0
    return ClaimRow("critical acceleration gain of the Fig. 5b static grip (linearised) [A s^2/m]",
                    "Sec. II: a 'as high as possible consistent with stable operation'; Sec. IV: a = -0.11",
                    f"{a_crit:.5f} (a = -0.11 is {100 * margin:.2f} % inside)",
                    "within 1 % of -0.11 and a = -0.11 stable (the paper prints the gain to two figures)",
                    abs(margin) <= 0.01 and a_crit < F.PAPER_A, REPRODUCED, "Sec. II, Sec. IV, App. B")


def claim_critical_damping() -> ClaimRow:
    b = critical_velocity_gain(500.0, GripperParams())
    return ClaimRow("critical velocity gain at c = 500 A/m, eq. (29) [A s/m]", "14.95", f"{b:.3f}",
                    "+-0.5 %: printed to four digits; (29) is arithmetic on App. B's constants",
                    abs(b / 14.95 - 1) <= 5e-3, DESIGN_INPUT, "Sec. IV, eq. (29)")


CLAIMS: tuple[Claim, ...] = (
    Claim("fig4a_saturation", claim_fig4a_saturation),
    Claim("fig4a_current_peak", claim_fig4a_current_peak),
    Claim("fig4a_back_emf", claim_fig4a_back_emf),
    Claim("fig4a_underdamped", claim_fig4a_underdamped),
    Claim("fig4b_overshoot", claim_fig4b_overshoot),
    Claim("fig4b_face_switching", claim_fig4b_face_switching),
    Claim("fig4b_current_ripple", claim_fig4b_current_ripple),
    Claim("fig5a_several", claim_fig5a_several),
    Claim("fig5a_peak", claim_fig5a_peak, xfail=FIG5_XFAIL),
    Claim("fig5b_peak", claim_fig5b_peak, xfail=FIG5_XFAIL),
    Claim("fig5_cut", claim_fig5_cut, xfail=FIG5_XFAIL),
    Claim("fig5_ball_settles_faster", claim_fig5_ball_settles_faster),
    Claim("effective_mass", claim_effective_mass,
          xfail="App. B's constants give 2.85 % for a = -0.11; the paper's 'about 10 %' (Fig. 5) and 'about 5 %' "
                "(Fig. 6a) for the same gain disagree with each other and with its constants"),
    Claim("fig6a_minimum", claim_fig6a_minimum),
    Claim("fig6a_ends", claim_fig6a_ends),
    Claim("fig6b_flat", claim_fig6b_flat),
    Claim("fig6b_rises", claim_fig6b_rises),
    Claim("fig6b_ineffective", claim_fig6b_ineffective,
          xfail="at 1e4 N s/m the first peak is the ball damping times the touch-down speed, set before the "
                "drivers respond, so the ratio equals the touch-down speed ratio: a = -0.11 with Fig. 5's b slows "
                "the approach by 12 %, which the paper's 'totally ineffective' leaves out"),
    Claim("fig7_best", claim_fig7_best, slow=True, xfail=FIG7_XFAIL),
    Claim("fig7_high_gain", claim_fig7_high_gain, slow=True),
    Claim("fig7_low_gain", claim_fig7_low_gain, slow=True, xfail=FIG7_XFAIL),
    Claim("fig8", claim_fig8),
    Claim("fig9_after_100ms", claim_fig9_after_100ms),
    Claim("fig9_after_150ms", claim_fig9_after_150ms),
    Claim("fig9_centred", claim_fig9_centred),
    Claim("fig10_errors_100us", claim_fig10_errors_100us),
    Claim("fig10_errors_10ms", claim_fig10_errors_10ms),
    Claim("fig10_identical_100us", claim_fig10_identical_100us),
    Claim("fig10_distorted_10ms", claim_fig10_distorted_10ms),
    Claim("sampling_rate", claim_sampling_rate),
    Claim("sec5_omega1", claim_sec5_omega1),
    Claim("sec5_omega2", claim_sec5_omega2),
    Claim("sec5_eq27", claim_sec5_eq27),
    Claim("sec5_frequency_rise", claim_sec5_frequency_rise),
    Claim("sec5_noise_limit", claim_sec5_noise_limit,
          xfail="with 90 dB noise the model stays chatter-free down to a mass ratio of 0.5, below the paper's "
                "measured 0.64 (the paper's s/n is a bound, '> 90 dB'; chatter is our stability criterion)"),
    Claim("sec5_noiseless_limit", claim_sec5_noiseless_limit,
          xfail="the noiseless model's step response still decays at the grid's largest mass reduction (85 %); "
                "the paper's simulation went unstable at about 55 %"),
    Claim("sec5_settling", claim_sec5_settling),
    Claim("stiffness_range", claim_stiffness_range),
    Claim("static_stiffness", claim_static_stiffness),
    Claim("dac_resolution", claim_dac_resolution),
    Claim("spring_rate", claim_spring_rate),
    Claim("critical_damping", claim_critical_damping),
    Claim("acceleration_gain_margin", claim_acceleration_gain_margin),
)
CLAIMS_BY_ID = claims_by_id(CLAIMS)
