"""Reproduce the figures and numbers of M. K. Brown, "A Controlled Impedance Robot Gripper" (1985).

    python -m eval.reproduce_brown1985 [--out out/brown1985] [--quick]

Writes one PNG page per single-run figure (Figs. 4a, 4b, 5a, 5b, 8, 9, 10, and 10 at 100 us), the sweeps
(Figs. 6a, 6b, 7), the sampling study and the Sec. V acceleration-feedback study, and ``table.md`` /
``table.json``: each claim of the paper, the paper's value, the simulated value, the tolerance and pass/fail.
Settings and measures live in :mod:`impedance_envs.gripper.figures` (shared with the tests).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from impedance_envs.gripper import TRAVEL, GripperParams, critical_velocity_gain
from impedance_envs.gripper import figures as F
from impedance_envs.gripper.metrics import first_impact, settle_time


@dataclass
class Args:
    out: str = "out/brown1985"
    """directory for the PNGs and the table"""
    quick: bool = False
    """coarse sweeps (for a smoke run); the single-run figures are the same"""


def parse_args() -> Args:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=Args.out, help="output directory")
    p.add_argument("--quick", action="store_true", help="coarse sweeps")
    a = p.parse_args()
    return Args(out=a.out, quick=a.quick)


rows: list[dict] = []


def claim(where: str, text: str, paper, sim, tolerance: str, ok: bool) -> None:
    """One row of the table: the paper's value, ours, the tolerance we test it against, pass/fail."""
    rows.append(dict(where=where, claim=text, paper=paper, simulated=sim, tolerance=tolerance,
                     result="pass" if ok else "FAIL"))


def fmt(x, digits=3):
    if isinstance(x, (float, np.floating)):
        return f"{x:.{digits}g}"
    return str(x)


def stability_margin_figure(path):
    """Critical acceleration gain of the static grip (linearised, impedance_envs.gripper.linearize) over the
    GripperGrasp-v0 object stiffness and grip force, with the decay (or growth) time at a = -0.11."""
    from impedance_envs.gripper.linearize import stability_map

    m = stability_map()
    plt = F._pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(6.5, 7), sharex=True)
    for i, f in enumerate(m.force):
        ax[0].semilogx(m.stiffness, m.critical_a[i], "o-", label=f"grip {f:g} N")
        ax[1].semilogx(m.stiffness, m.damping_time[i] * 1e3, "o-", label=f"grip {f:g} N")
    ax[0].axhline(m.a, color="r", lw=0.8, label="a = -0.11 (paper, env baseline)")
    ax[0].set_ylabel("critical a [A s^2/m]")
    ax[1].axhline(0.0, color="k", lw=0.6)
    ax[1].set_ylabel("decay time at a = -0.11 [ms]\n(< 0: growth time, unstable)")
    ax[1].set_xlabel("ball contact stiffness [N/m]")
    for a in ax:
        a.grid(True, which="both", lw=0.3)
        a.legend(fontsize=7)
    fig.suptitle("Stability of the static grip (linearised), GripperGrasp-v0 range\n" + m.notes, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return m


def main() -> None:
    args = parse_args()
    rows.clear()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.time()
    base = GripperParams()

    # ---- single-run figures: one page each -------------------------------------------------------------
    runs = F.paper_runs()
    traj = {}
    for key, run in tqdm(runs.items(), desc="figures"):
        traj[key] = run.simulate()
        F.plot_page(traj[key], run.title, out / f"{key}.png", run.notes)

    # ---- Fig. 4 (backlash H = 1 mm) ---------------------------------------------------------------------
    t4a = traj["fig4a"]
    v, i = t4a.motor_voltage[:, 1], t4a.motor_current[:, 1]  # right finger: closes toward -x
    # first swing: from the step to the first zero crossing of the finger
    first = t4a.time < t4a.time[np.flatnonzero(t4a.finger_position[:, 1] <= 0.0)[0]]
    sat = first & (np.abs(v) >= base.voltage_limit - 1e-6)
    end_sat = int(np.flatnonzero(sat)[-1])  # last saturated sample of the first swing
    i_peak = float(np.abs(i[: end_sat + 1]).max())
    i_end = float(np.abs(i[end_sat]))
    claim("Fig. 4a", "voltage saturates at the 50 V limit", 50.0, float(np.abs(v).max()), ">= 49.9 V",
          np.abs(v).max() >= 49.9)
    claim("Fig. 4a", "current goes to nearly 8 A (limit 8 A)", 8.0, i_peak, "7.5-8.0 A", 7.5 <= i_peak <= 8.0 + 1e-9)
    claim("Fig. 4a", "then ramps down with back-EMF while V is saturated (|I| at end of saturation / peak)",
          "< 1 (ramp)", i_end / i_peak, "< 0.9", i_end / i_peak < 0.9)
    over_a = float(-t4a.finger_position[:, 1].min() / F.FULLY_OPEN)
    claim("Fig. 4a", "position feedback alone is underdamped (overshoot / step)", "'obviously inadequate'", over_a,
          "> 0.5", over_a > 0.5)
    t4b = traj["fig4b"]
    over_b = float(-t4b.finger_position[:, 1].min() / F.FULLY_OPEN)
    claim("Fig. 4b", "velocity feedback: 'a few percent' overshoot", "a few %", over_b, "0.3-5 %",
          0.003 <= over_b <= 0.05)
    ts4 = settle_time(t4b.time, t4b.finger_position[:, 1], 0.0, 0.02 * F.FULLY_OPEN)
    sw = F.gear_face_switch_times(t4b, 1)
    late = t4b.time >= ts4
    ripple4 = float(t4b.motor_current[late, 1].std())
    claim("Fig. 4b", "after settling the gear keeps switching faces (switches after 2 % settling)", "continual",
          int((sw > ts4).sum()), ">= 3", (sw > ts4).sum() >= 3)
    claim("Fig. 4b", "... a small oscillation in the drive current (std after settling, A)", "small", ripple4,
          "0.005-0.5 A", 0.005 <= ripple4 <= 0.5)

    # ---- Fig. 5 ------------------------------------------------------------------------------------------
    t5a, t5b = traj["fig5a"], traj["fig5b"]
    fi_a = first_impact(t5a.time, t5a.contact_force)
    fi_b = first_impact(t5b.time, t5b.contact_force)
    grip = F.static_grip(t5a)
    several = float(t5a.contact_force.max() / grip)
    claim("Fig. 5a", "peak impact several times the static grip (peak / grip)", "several", several, ">= 2",
          several >= 2)
    claim("Fig. 5a", "first impact peak without acceleration feedback [N]", 50.0, fi_a.peak,
          "info (read off the plot)", True)
    claim("Fig. 5b", "first impact peak with a = -0.11 [N]", 20.0, fi_b.peak, "info (read off the plot)", True)
    cut = 1.0 - fi_b.peak / fi_a.peak
    claim("Fig. 5", "acceleration feedback cuts the first impact 'by tens of percent' (paper 50->20 N)", 0.6, cut,
          "0.2-0.6", 0.2 <= cut <= 0.6)
    m_left = (base.effective_mass + F.PAPER_A * base.force_per_amp) / base.effective_mass
    claim("Fig. 5b/6", "effective mass left by a = -0.11 (Sec. II (17))", "5-10 %", m_left,
          "2.5-10 % (paper's two statements, factor 2)", 0.025 <= m_left <= 0.10)
    band = 2e-4
    st_a = settle_time(t5a.time, t5a.ball_position, t5a.ball_position[-1], band)
    st_b = settle_time(t5b.time, t5b.ball_position, t5b.ball_position[-1], band)
    claim("Fig. 5", "ball position stabilises faster with acceleration feedback (0.2 mm settling, s)",
          "faster", f"{st_a:.3f} -> {st_b:.3f}", "with < without", st_b < st_a)

    # ---- Figs. 6a, 6b, 7: sweeps ------------------------------------------------------------------------
    if args.quick:
        k_vals, p_vals, c_vals = np.logspace(2, 6, 5), np.logspace(-2, 4, 4), (10, 100, 500, 5000)
    else:
        k_vals, p_vals = np.logspace(2, 6, 17), np.logspace(-2, 4, 13)
        c_vals = (10, 20, 30, 50, 70, 100, 150, 200, 300, 500, 700, 1000, 2000, 3000, 5000)
    s6a = F.sweep_ball_stiffness(k_vals, progress=tqdm)
    s6b = F.sweep_ball_damping(p_vals, progress=tqdm)
    s7 = F.sweep_position_gain(c_vals, progress=tqdm)
    for s in (s6a, s6b, s7):
        F.plot_sweep(s, out / f"{s.key}.png")
    r6a = s6a.ratio
    i_min = int(np.argmin(r6a))
    claim("Fig. 6a", "ratio smallest at moderate stiffness (~1e4 N/m): stiffness of the minimum", 1e4,
          float(s6a.x[i_min]), "3e3-3e4 N/m", 3e3 <= s6a.x[i_min] <= 3e4)
    claim("Fig. 6a", "only slightly reduced at 1e2 and 1e6 N/m (ratios at the ends)", "near 1",
          f"{r6a[0]:.3f}, {r6a[-1]:.3f} (min {r6a[i_min]:.3f})", "both >= min + 0.15",
          r6a[0] >= r6a[i_min] + 0.15 and r6a[-1] >= r6a[i_min] + 0.15)
    r6b = s6b.ratio
    low = s6b.x <= 10.0
    claim("Fig. 6b", "damping has little effect up to ~10 N s/m (ratio spread for 0.01-10)", "flat",
          float(np.ptp(r6b[low])), "< 0.06", np.ptp(r6b[low]) < 0.06)
    hi = s6b.x >= 100.0
    claim("Fig. 6b", "above ~10 N s/m acceleration feedback loses effect (min ratio for >= 100 vs at 1)", "rises",
          f"{r6b[hi].min():.3f} vs {r6b[s6b.x == 1.0][0]:.3f}", ">= +0.1", r6b[hi].min() >= r6b[s6b.x == 1.0][0] + 0.1)
    claim("Fig. 6b", "'totally ineffective' at very large damping (ratio at 1e4 N s/m)", "~1", float(r6b[-1]),
          ">= 0.95", r6b[-1] >= 0.95)
    r7 = s7.ratio
    best = float(s7.x[int(np.argmin(r7))])
    claim("Fig. 7", "position gains 50-200 A/m have the greatest effect (gain of the smallest ratio)", "50-200",
          best, "50-200 A/m", 50 <= best <= 200)
    claim("Fig. 7", "very high gains adverse (ratio at 5000 A/m vs best)", "near 1",
          f"{r7[-1]:.3f} vs {r7.min():.3f}", ">= best + 0.2", r7[-1] >= r7.min() + 0.2)
    claim("Fig. 7", "very low gains adverse (ratio at 10 A/m vs best)", "near 1",
          f"{r7[0]:.3f} vs {r7.min():.3f}", ">= best + 0.2", r7[0] >= r7.min() + 0.2)

    # ---- Fig. 8 ------------------------------------------------------------------------------------------
    t8 = traj["fig8"]
    r8 = float(t8.contact_force.max() / F.static_grip(t8))
    claim("Fig. 8", "50 ms exponential inputs + acceleration feedback: impact little more than static grip "
          "(peak / grip)", "little > 1", r8, "1.0-1.2", 1.0 <= r8 <= 1.2)

    # ---- Figs. 9, 10 --------------------------------------------------------------------------------------
    t9 = traj["fig9"]
    cm_ratio = F.common_mode_residual(t9, 0.1) / F.common_mode_residual(t5a, 0.1)
    cm_ratio_late = F.common_mode_residual(t9, 0.15) / F.common_mode_residual(t5a, 0.15)
    claim("Fig. 9", "common-mode finger oscillation removed (RMS of (x1+x2)/2 after 0.1 s, Fig. 9 / Fig. 5a)",
          "'almost entirely eliminated'", cm_ratio, "<= 0.5", cm_ratio <= 0.5)
    claim("Fig. 9", "... after 0.15 s", "'almost entirely eliminated'", cm_ratio_late, "<= 0.25",
          cm_ratio_late <= 0.25)
    ev100, ea100 = F.typical_differentiator_error(traj["fig10_100us"])
    ev10, ea10 = F.typical_differentiator_error(traj["fig10"])
    claim("Fig. 10", "100 us poles: estimate errors typically <= ~10 % (90th pct, vel / acc)", 0.10,
          f"{ev100:.3f} / {ea100:.3f}", "both <= 0.10", max(ev100, ea100) <= 0.10)
    claim("Fig. 10", "10 ms poles: large estimate errors (90th pct, vel / acc)", "'obvious distortion'",
          f"{ev10:.3f} / {ea10:.3f}", "both >= 0.3", min(ev10, ea10) >= 0.3)
    ideal9 = F.FigureRun("fig9_10us", "", runs["fig9"].gains, runs["fig9"].ball, (0.0, 0.0),
                         base.replace(differentiator_tau=1e-5)).simulate()
    d100 = float(np.abs(traj["fig10_100us"].finger_position - ideal9.finger_position).max())
    d10ms = float(np.abs(traj["fig10"].finger_position - ideal9.finger_position).max())
    claim("Fig. 10", "100 us: mechanical response virtually identical to 10 us (max finger difference, mm)",
          "identical", d100 * 1e3, "<= 0.1 mm", d100 <= 1e-4)
    claim("Fig. 10", "10 ms: response distorted (max finger difference vs 10 us, mm)", "distorted", d10ms * 1e3,
          ">= 0.5 mm", d10ms >= 5e-4)

    # ---- sampling study ------------------------------------------------------------------------------------
    rates = (1000.0, 2000.0, 5000.0, 20000.0) if args.quick else F.SAMPLE_RATES
    samp = F.sampling_study(rates, progress=tqdm)
    F.plot_sampling(samp, out / "sampling.png")
    need = F.required_sample_rate(samp)
    claim("Sec. IV", "zero-order-hold drivers need about 5 kHz (first impact within 10 %, grip ripple <= 5 %)",
          5000.0, need, "2.5-10 kHz", 2500 <= need <= 10000)

    # ---- Section V: measured masses --------------------------------------------------------------------------
    mm = F.measured_mass_params()
    w1, _ = F.step_resonance(mm)
    w2, _ = F.step_resonance(mm.replace(finger_mass=mm.finger_mass - F.SEC5_FINGER))
    claim("Sec. V", "k = 3900 N/m, measured masses: omega1 [rad/s]", 154.2, w1, "+-1 %", abs(w1 / 154.2 - 1) <= 0.01)
    claim("Sec. V", "finger (33.12 g) removed: omega2 [rad/s]", 172.6, w2, "+-1 %", abs(w2 / 172.6 - 1) <= 0.01)
    k27 = F.spring_from_two_masses(F.SEC5_FINGER, w1, w2)
    claim("Sec. V", "eq. (27) recovers k from omega1, omega2 [N/m]", 3900.0, k27, "+-5 % (x10 error gain of (27))",
          abs(k27 / 3900 - 1) <= 0.05)
    m2 = k27 / w1**2 - F.SEC5_FINGER
    claim("Sec. V", "eq. (26): m2 = k/omega1^2 - m1 [g]", 131.0, m2 * 1e3, "+-5 %", abs(m2 * 1e3 / 131 - 1) <= 0.05)
    ratios = (1.0, 0.8, 0.64, 0.5, 0.4, 0.2) if args.quick else \
        (1.0, 0.9, 0.8, 0.7, 0.64, 0.6, 0.55, 0.5, 0.45, 0.4, 0.35, 0.3, 0.25, 0.2, 0.15)
    acc = F.acceleration_study(ratios, progress=tqdm)
    F.plot_acceleration_study(acc, out / "sec5_acceleration.png")
    smap = stability_margin_figure(out / "stability_map.png")
    ok = np.isfinite(smap.critical_a)
    stable = smap.critical_a[ok] < smap.a
    claim("Sec. II / env", "linearised static grip at a = -0.11, env differentiators (100 us): objects stable / all",
          "info (edge of stability)", f"{int(stable.sum())}/{int(ok.sum())} (critical a "
          f"{np.nanmax(smap.critical_a):.4f} to {np.nanmin(smap.critical_a):.4f})", "info", True)
    i64 = int(np.argmin(np.abs(acc.mass_ratio - 0.64)))
    claim("Sec. V (28)", "mass ratio 0.64 raises the resonance ~20 % (1/sqrt(0.64) = 1.25): omega(a)/omega(0)", 1.25,
          float(acc.frequency_ratio[i64]), "1.15-1.35", 1.15 <= acc.frequency_ratio[i64] <= 1.35)
    nl = acc.noise_limited_ratio()
    claim("Sec. V (28)", "noise limits the gain: smallest mass ratio without gear chatter at rest (90 dB)", 0.64, nl,
          "0.45-0.8", 0.45 <= nl <= 0.8)
    il = acc.ideal_limit_ratio()
    claim("Sec. V", "simulated (noiseless) limit is higher: mass reduction at the stability limit "
          "(paper's simulation: ~55 %)", 0.55, 1 - il, "> noise-limited reduction and >= 0.55",
          (1 - il) > (1 - nl) and 1 - il >= 0.55)
    ts = F.high_gain_settling()
    claim("Sec. V", "~30 ms settling at high position gain (c = 2000 A/m, 1 cm step, 2 %, hardware preset) [ms]",
          30.0, ts * 1e3, "15-45 ms", 0.015 <= ts <= 0.045)
    ks = F.stiffness_steps()
    dk = float(np.diff(ks).mean())
    claim("Sec. II", "finger stiffness 0-23,000 N/m (8-bit MDAC, top level) [N/m]", 23000.0, float(ks[-1]), "+-1 %",
          abs(ks[-1] / 23000 - 1) <= 0.01)
    claim("Sec. II", "in steps of about 90 N/m [N/m]", 90.0, dk, "85-95 N/m", 85 <= dk <= 95)
    k10 = F.measured_static_stiffness(10 * GripperParams.hardware().max_position_gain / 255)
    claim("Sec. II", "simulated static stiffness at MDAC level 10 [N/m] (= 10 steps)", 10 * dk, k10, "+-3 %",
          abs(k10 / (10 * dk) - 1) <= 0.03)
    lsb = TRAVEL / (2**GripperParams.hardware().command_bits - 1)
    claim("Sec. II", "10-bit command DAC resolution [um]", 40.0, lsb * 1e6, "+-10 %", abs(lsb * 1e6 / 40 - 1) <= 0.1)
    claim("Sec. IV", "c = 500 A/m is a spring of about 2750 N/m", 2750.0, 500 * base.force_per_amp, "+-1 %",
          abs(500 * base.force_per_amp / 2750 - 1) <= 0.01)
    b29 = critical_velocity_gain(500.0, base)
    claim("Sec. IV / (29)", "critical damping at c = 500: b [A s/m]", 14.95, b29, "+-0.5 %", abs(b29 / 14.95 - 1) <= 5e-3)

    # ---- table ------------------------------------------------------------------------------------------------
    elapsed = time.time() - t_start
    meta = dict(command="python -m eval.reproduce_brown1985" + (" --quick" if args.quick else ""),
                elapsed_s=round(elapsed, 1), figures=sorted(p.name for p in out.glob("*.png")),
                sweeps={s.key: dict(x=s.x.tolist(), without=s.without.tolist(), with_=s.with_.tolist(),
                                    ratio=s.ratio.tolist()) for s in (s6a, s6b, s7)},
                sampling=dict(rates=samp.rates.tolist(), impact_change=samp.impact_change.tolist(),
                              relative_ripple=samp.relative_ripple.tolist()),
                acceleration=dict(mass_ratio=acc.mass_ratio.tolist(), frequency_ratio=acc.frequency_ratio.tolist(),
                                  decay=acc.decay.tolist(), chatter=acc.chatter.tolist()))

    def jsonable(x):
        if isinstance(x, (np.floating, float)):
            return None if not math.isfinite(x) else float(x)
        if isinstance(x, (np.integer,)):
            return int(x)
        return x

    (out / "table.json").write_text(json.dumps(
        dict(meta=meta, rows=[{k: jsonable(v) for k, v in r.items()} for r in rows]), indent=1))
    lines = ["| where | claim | paper | simulated | tolerance | result |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['where']} | {r['claim']} | {fmt(r['paper'])} | {fmt(r['simulated'])} | "
                     f"{r['tolerance']} | {r['result']} |")
    n_pass = sum(r["result"] == "pass" for r in rows)
    lines.append(f"\n{n_pass}/{len(rows)} pass; {elapsed:.0f} s; settings: see impedance_envs/gripper/figures.py")
    lines.append("\n## Figures\n")
    for key, run in runs.items():
        lines.append(f"- `{key}.png`: {run.title}. {run.notes}")
    for s in (s6a, s6b, s7):
        lines.append(f"- `{s.key}.png`: {s.title}; {s.notes}; a = {F.PAPER_A} vs 0")
    lines.append(f"- `sampling.png`: first impact and static-grip ripple vs zero-order-hold rate; {samp.notes}")
    lines.append(f"- `sec5_acceleration.png`: resonance ratio vs mass ratio and gear chatter at rest; {acc.notes}")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
