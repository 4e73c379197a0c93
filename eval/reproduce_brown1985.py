"""Reproduce the figures and numbers of M. K. Brown, "A Controlled Impedance Robot Gripper" (1985).

    python -m eval.reproduce_brown1985 [--out out/brown1985] [--quick]

Writes one PNG page per single-run figure (Figs. 4a, 4b, 5a, 5b, 8, 9, 10, and 10 at 100 us), the sweeps
(Figs. 6a, 6b, 7), the sampling study and the Sec. V acceleration-feedback study, and ``table.md`` /
``table.json``: the rows of :data:`impedance_envs.gripper.claims.CLAIMS` (each claim of the paper, the paper's
value, the simulated value, the tolerance and its justification, the kind and the verdict; the same functions
the tests assert). Settings and measures live in :mod:`impedance_envs.gripper.figures`. ``--quick`` leaves out
the slow rows (Fig. 7 over start perturbations) and their figure; every other row is the same. The table is
written by :func:`impedance_envs.claims.write_table` (the format of both papers' tables); this script adds its
own sections: the Fig. 7 table and the list of figures.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

from impedance_envs._cli import output_dir, parse, run_cli
from impedance_envs.claims import claim_rows, write_table
from impedance_envs.gripper import claims as K
from impedance_envs.gripper import figures as F

if TYPE_CHECKING:
    from impedance_envs.gripper.linearize import StabilityMap


@dataclass
class Args:
    """Reproduce the figures and numbers of Brown (1985)."""

    out: str = "out/brown1985"
    """directory for the PNGs and the table"""
    quick: bool = False
    """leave out the slow claims (Fig. 7) and their figure; the other rows are the full ones"""


def parse_args(argv: list[str] | None = None) -> Args:
    return parse(Args, argv, description=__doc__)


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


@dataclass
class Studies:
    """The experiments beside the single runs, computed once and shared by the figures, the rows and the
    table's own sections (``fig7``: None under ``--quick``)."""

    sweeps: list[F.Sweep]
    fig7: F.RobustSweep | None
    sampling: F.SamplingStudy
    acceleration: F.AccelerationStudy
    stability_map: StabilityMap


def figures(out, quick: bool) -> Studies:
    """One PNG page per single-run figure and per study; the claims read the same cached runs."""
    for key, run in tqdm(K.RUNS.items(), desc="figures"):
        F.plot_page(K.traj(key), run.title, out / f"{key}.png", run.notes)
    st = Studies([K.sweep_6a(), K.sweep_6b()], None if quick else K.sweep_7(), K.sampling(), K.acceleration(),
                 stability_margin_figure(out / "stability_map.png"))
    for s in st.sweeps:
        F.plot_sweep(s, out / f"{s.key}.png")
    if st.fig7 is not None:
        F.plot_robust_sweep(st.fig7, out / "fig7.png")
    F.plot_sampling(st.sampling, out / "sampling.png")
    F.plot_acceleration_study(st.acceleration, out / "sec5_acceleration.png")
    return st


def meta(out, st: Studies, quick: bool, elapsed: float) -> dict:
    """table.json's ``meta``: the command, the run time, the figure files and the studies' numbers (the
    writer adds the summary and the slow rows skipped)."""
    samp, acc, smap = st.sampling, st.acceleration, st.stability_map
    ok = np.isfinite(smap.critical_a)
    m = dict(command="python -m eval.reproduce_brown1985" + (" --quick" if quick else ""),
             elapsed_s=round(elapsed, 1), figures=sorted(p.name for p in out.glob("*.png")),
             sweeps={s.key: dict(x=s.x.tolist(), without=s.without.tolist(), with_=s.with_.tolist(),
                                 ratio=s.ratio.tolist()) for s in st.sweeps},
             sampling=dict(rates=samp.rates.tolist(), impact_change=samp.impact_change.tolist(),
                           relative_ripple=samp.relative_ripple.tolist()),
             acceleration=dict(mass_ratio=acc.mass_ratio.tolist(), frequency_ratio=acc.frequency_ratio.tolist(),
                               decay=acc.decay.tolist(), chatter=acc.chatter.tolist()),
             stability_map=dict(stiffness=smap.stiffness.tolist(), force=list(smap.force),
                                critical_a=[[None if not math.isfinite(v) else float(v) for v in r]
                                            for r in smap.critical_a],
                                stable_at_a=int((smap.critical_a[ok] < smap.a).sum()), finite=int(ok.sum())))
    s7 = st.fig7
    if s7 is not None:
        m["fig7"] = dict(x=s7.x.tolist(), offsets=s7.offsets.tolist(), ratio=s7.ratio.tolist(),
                         mean_ratio=s7.mean_ratio.tolist(), spread=s7.spread.tolist(),
                         touchdown_without=s7.touchdown_without.tolist(), touchdown_with=s7.touchdown_with.tolist())
    return m


def fig7_section(s7: F.RobustSweep) -> list[str]:
    """table.md's Fig. 7 table: the first-impact ratio over start perturbations per position gain."""
    lines = ["## Fig. 7 over start perturbations", "",
             "| c [A/m] | mean ratio | std | min | max | nominal start | touch-down a=0 [m/s] | "
             "touch-down a=-0.11 [m/s] | touch-down ratio |",
             "|---|---|---|---|---|---|---|---|---|"]
    r7 = s7.ratio
    for i, c in enumerate(s7.x):
        lines.append(f"| {c:g} | {s7.mean_ratio[i]:.3f} | {s7.spread[i]:.3f} | {r7[i].min():.3f} | "
                     f"{r7[i].max():.3f} | {r7[i, 0]:.3f} | {s7.touchdown_without[i].mean():.3f} | "
                     f"{s7.touchdown_with[i].mean():.3f} | {s7.touchdown_ratio[i]:.2f} |")
    return lines + ["", s7.notes, ""]


def figure_list(st: Studies) -> list[str]:
    """table.md's list of the PNG pages and what each shows."""
    lines = ["## Figures", ""]
    lines += [f"- `{key}.png`: {run.title}. {run.notes}" for key, run in K.RUNS.items()]
    lines += [f"- `{s.key}.png`: {s.title}; {s.notes}; a = {F.PAPER_A} vs 0" for s in st.sweeps]
    if st.fig7 is not None:
        lines.append(f"- `fig7.png`: {st.fig7.title}; {st.fig7.notes}; mean, min-max band, nominal start; "
                     "touch-down speeds")
    lines.append("- `sampling.png`: first impact and static-grip ripple vs zero-order-hold rate; "
                 f"{st.sampling.notes}")
    lines.append("- `sec5_acceleration.png`: resonance ratio vs mass ratio and gear chatter at rest; "
                 f"{st.acceleration.notes}")
    lines.append(f"- `stability_map.png`: critical a of the linearised static grip; {st.stability_map.notes}")
    return lines


def reproduce(args: Args) -> None:
    out = output_dir(args.out, "--out")
    t_start = time.time()
    st = figures(out, args.quick)
    rows = claim_rows(K.CLAIMS, include_slow=not args.quick)
    skipped = [c.id for c in K.CLAIMS if c.slow and args.quick]
    elapsed = time.time() - t_start
    sections = (fig7_section(st.fig7) if st.fig7 is not None else []) + figure_list(st)
    text = write_table(out, rows, meta(out, st, args.quick, elapsed), skipped=skipped, sections=sections,
                       note=f"{elapsed:.0f} s; settings: impedance_envs/gripper/figures.py, claims.py")
    print(text, end="")


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, reproduce, argv, description=__doc__)


if __name__ == "__main__":
    main()
