"""Reproduce the figures and numbers of H. Kazerooni, "Direct-Drive Active Compliant End Effector
(Active RCC)", IEEE J. Robotics Automat. 4(3), 1988.

    python -m eval.reproduce_kazerooni1988 [--out out/kazerooni1988] [--quick]

    python -m eval.reproduce_kazerooni1988 --sh-reading sum_consistent   # the other reading of Sec. VI

Writes PNG analogues of Figs. 9, 10/(3), 12, 14, 15, 16-17, 18, the stability sweep of Section V
(H against the environment stiffness E: the simulated boundary beside (12), (13), (14) and the exact
sampled-loop bound), the Fig. 6 frequency shaping, one deburring pass, and ``table.md`` /
``table.json``. The table rows are the claim functions of :mod:`impedance_envs.rcc.figures`
(``figures.CLAIMS``; tests/test_rcc_reproduction.py asserts the same functions), each with the paper's
value, the simulated value, the tolerance and why, the verdict and its kind (reproduced / design
input), written by :func:`impedance_envs.claims.write_table` (the format of both papers' tables, with the
known non-reproductions and their reasons); this script adds the count of Section VI's printed numbers each
S/H reading keeps.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import mujoco
import numpy as np

from impedance_envs._cli import output_dir, parse, run_cli
from impedance_envs.claims import claim_rows, write_table
from impedance_envs.baselines.rcc import RccFixedHBaseline
from impedance_envs.rcc import control as C
from impedance_envs.rcc import figures as F
from impedance_envs.rcc import model as M
from impedance_envs.rcc.envs import RccDeburrEnv
from impedance_envs.rcc.params import IN_PER_LBF, INCH, LBF, SH_READINGS, RccParams

AXES = F.AXES


#: The readings of Section VI's S/H sentences (:data:`impedance_envs.rcc.params.SH_READINGS`).
ShReading = Literal[tuple(sorted(SH_READINGS))]


@dataclass
class Args:
    """Reproduce the figures and numbers of Kazerooni (1988)."""

    out: str = "out/kazerooni1988"
    """directory for the PNGs and the table"""
    quick: bool = False
    """coarse sweeps and no slow claim rows (smoke run)"""
    sh_reading: ShReading = "printed_axes"
    """reading of Section VI's S/H sentences (RccParams.sh_reading)"""


def parse_args(argv: list[str] | None = None) -> Args:
    return parse(Args, argv, description=__doc__)


def scorecard_section(scorecards: dict[str, dict[str, bool]]) -> list[str]:
    """table.md's count of Section VI's printed numbers each S/H reading keeps."""
    lines = ["## Printed numbers of Section VI each reading keeps (figures.sh_reading_scorecard)", ""]
    for reading, sc in scorecards.items():
        kept = [k for k, v in sc.items() if v]
        lines.append(f"- `{reading}`: {len(kept)} of {len(sc)} ({', '.join(kept)})")
    return lines


def mechanism_plots(out: Path, P: RccParams, quick: bool):
    # (3): straight line, MuJoCo trajectories for l5 from (4) and 10 / 20 % longer
    alphas = np.radians(np.linspace(-5, 5, 21))
    fig, ax = plt.subplots(figsize=(6, 4))
    for scale, style in ((1.0, "o"), (1.1, "s"), (1.2, "^")):
        p = P.replace(endpoint_length=scale * P.l5)
        y0 = F._endpoint(*F._posed(p, 0, 0))[1]
        sim = [(F._endpoint(*F._posed(p, a, 0))[1] - y0) / INCH for a in alphas]
        ax.plot(np.degrees(alphas), sim, style, label=f"MuJoCo, l5 = {scale:.1f} x eq. (4)")
        ax.plot(np.degrees(alphas), [M.straight_line_deviation_eq3(a, p) / INCH for a in alphas], "k-", lw=0.8)
    ax.set(xlabel="alpha = delta theta1 [deg]", ylabel="delta e (Xn) [in]", title="Eq. (3): Xn deviation (lines: (3))")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "eq3_straight_line.png", dpi=120)
    plt.close(fig)
    # Fig. 9: manipulability
    n = 11 if quick else 21
    degs = np.linspace(-5, 5, n)
    m = M.build_model(P)
    d = mujoco.MjData(m)
    W = np.zeros((n, n))
    for i, a in enumerate(degs):
        for j, b in enumerate(degs):
            d.qpos[:] = M.qpos_from_motors(math.radians(a), math.radians(b), P)
            mujoco.mj_forward(m, d)
            W[i, j] = M.manipulability_eq2(*M.mujoco_j0_m0(m, d))
    fig = plt.figure(figsize=(6, 4.5))
    ax = fig.add_subplot(projection="3d")
    A, B = np.meshgrid(degs, degs, indexing="ij")
    ax.plot_surface(A, B, W, cmap="viridis")
    ax.set(xlabel="d theta1 [deg]", ylabel="d theta4 [deg]", zlabel="omega_d",
           title="Fig. 9: dynamic manipulability (2)")
    fig.tight_layout()
    fig.savefig(out / "fig09_manipulability.png", dpi=120)
    plt.close(fig)


def servo_plots(out: Path, P: RccParams, quick: bool):
    g = C.design_gains(P)
    f = np.geomspace(0.1, 100, 400)
    w = 2 * np.pi * f
    f_meas = [0.5, 2, 5, 10, 15] if quick else [0.25, 0.5, 1, 2, 3, 5, 7, 10, 15, 20]
    h = (P.paper_tangential_compensator, P.paper_normal_compensator)
    for kind in ("G", "S", "A"):
        fig, axs = plt.subplots(1, 2, figsize=(10, 4))
        for axis in (0, 1):
            Gr, _, S = C.transfer_functions(g, w, axis)
            if kind == "G":
                y, label = np.abs(Gr), "|G| (model)"
            elif kind == "S":
                y, label = np.abs(S) / IN_PER_LBF, "|S| [in/lbf] (model)"
            else:
                y, label = np.abs(C.endpoint_admittance(g, w, axis, h[axis])) / IN_PER_LBF, "|S + G H| [in/lbf] (model)"
            meas = []
            for fm in f_meas:
                per = 2 if fm < 1 else 4
                r = F.measure_response(P, axis, fm, "G" if kind == "G" else "S", h=h if kind == "A" else (0.0, 0.0),
                                       periods=per, settle_periods=1)
                meas.append(abs(r) if kind == "G" else abs(r) / IN_PER_LBF)
            axs[axis].loglog(f, y, "k-", label=label)
            axs[axis].loglog(f_meas, meas, "o", label="MuJoCo + controller (measured)")
            axs[axis].axvline(15, color="grey", ls=":")
            axs[axis].set(xlabel="frequency [Hz]", title=AXES[axis])
            axs[axis].legend()
        name = {"G": "fig12_position_G", "S": "fig14_sensitivity_S", "A": "fig15_admittance"}[kind]
        fig.suptitle({"G": "Fig. 12: position transfer function G", "S": "Fig. 14: sensitivity S",
                      "A": "Fig. 15: endpoint admittance with the paper's H"}[kind] + f" ({P.sh_reading})")
        fig.tight_layout()
        fig.savefig(out / f"{name}.png", dpi=120)
        plt.close(fig)


def contact_plots(out: Path, P: RccParams):
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    for k, axis in enumerate((1, 0)):
        run = F.edge_run(P, axis)
        Fl = run["F"] / LBF
        axs[k].plot(run["t"], Fl[:, 1], label="F along Xn")
        axs[k].plot(run["t"], Fl[:, 0], label="F along Xt")
        axs[k].set(xlabel="time [s]", ylabel="force [lbf]",
                   title=f"Fig. {16 if axis == 1 else 17}: moved 0.5 in beyond the edge along {'Xn' if axis else 'Xt'}")
        axs[k].legend()
    fig.tight_layout()
    fig.savefig(out / "fig16_17_contact_forces.png", dpi=120)
    plt.close(fig)
    # Fig. 18
    sim = C.RccSim(P)
    t, q1, q4 = [], [], []
    for k in range(600):
        sim.tick(2e-3 if 100 <= k < 400 else 0.0, 0.0, P.paper_tangential_compensator, P.paper_normal_compensator)
        t.append(sim.time)
        q1.append(90 + math.degrees(sim.data.qpos[0]))
        q4.append(180 + math.degrees(sim.data.qpos[2]))
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(t, q1, label="theta1")
    ax.plot(t, q4, label="theta4")
    ax.set(xlabel="time [s]", ylabel="angle [deg]", title="Fig. 18: step on theta1 (2 mm along Xt)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig18_uncoupled_motion.png", dpi=120)
    plt.close(fig)


def stability_plots(out: Path, P: RccParams, quick: bool):
    g = C.design_gains(P)
    Es = np.geomspace(1e3, 3e5, 6 if quick else 12)
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    rows = {}
    for axis in (0, 1):
        sim_b = [F.stability_boundary(P, E, axis, h_hi=0.1, iterations=7 if quick else 10) for E in Es]
        exact = [C.bound_sampled(g, axis, E) for E in Es]
        b13 = [C.bound_eq13(g, axis, E) for E in Es]
        b14 = [C.bound_eq14(g, axis, E) for E in Es]
        ax = axs[axis]
        ax.loglog(Es, np.array(sim_b) / IN_PER_LBF, "o", ms=7, label="simulated boundary (MuJoCo)")
        ax.loglog(Es, np.array(exact) / IN_PER_LBF, "k-", label="exact sampled-loop bound")
        ax.loglog(Es, np.array(b13) / IN_PER_LBF, "--", label="(13) / (8): |HG| < |S + 1/E|, all w")
        ax.loglog(Es, np.array(b14) / IN_PER_LBF, ":", label="(14): |H| < S + 1/E in band")
        ax.axhline(C.bound_eq12(g, axis) / IN_PER_LBF, color="grey", lw=0.8, label="(12): H < S (rigid)")
        ph = (P.paper_tangential_compensator, P.paper_normal_compensator)[axis]
        ax.axhline(ph / IN_PER_LBF, color="r", lw=0.8, label="paper's H")
        ax.set(xlabel="environment stiffness E [N/m]", ylabel="largest stable H [in/lbf]", title=AXES[axis])
        ax.legend(fontsize=7)
        rows[axis] = (sim_b, exact, b13, b14)
    fig.suptitle(f"Section V: stability of contact against a spring wall, constant H ({P.sh_reading})")
    fig.tight_layout()
    fig.savefig(out / "stability_sweep.png", dpi=120)
    plt.close(fig)
    with open(out / "stability_sweep.json", "w") as fh:
        json.dump({"E": Es.tolist(), **{AXES[a]: {"sim": r[0], "sampled": r[1], "eq13": r[2], "eq14": r[3]}
                                       for a, r in rows.items()}}, fh, indent=1)


def fig6(out: Path, P: RccParams):
    g = C.design_gains(P)
    f = np.geomspace(0.1, 100, 400)
    w = 2 * np.pi * f
    fig, ax = plt.subplots(figsize=(6, 4))
    for h, fc, lab in ((P.paper_normal_compensator, None, "paper's constant H_n"),
                       (4e-3, 2 * np.pi * 3.0, "H_n = 4e-3 m/N low-passed at 3 Hz"), (0.0, None, "H = 0 (S only)")):
        ax.loglog(f, np.abs(C.endpoint_admittance(g, w, 1, h, fc)) / IN_PER_LBF, label=lab)
    ax.axvspan(1, 3, color="orange", alpha=0.2, label="robot oscillation band (env)")
    ax.axvspan(3, 20, color="green", alpha=0.1, label="burr band at 10 mm/s (env)")
    ax.set(xlabel="frequency [Hz]", ylabel="|dXn/dFn| [in/lbf]", title="Fig. 6: frequency-shaped normal admittance")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig06_frequency_shaping.png", dpi=120)
    plt.close(fig)


def deburr_plot(out: Path):
    env = RccDeburrEnv()  # the environment's own device (params.ENV_PARAMS)
    obs, _ = env.reset(seed=0, options={"part_seed": 1})
    pol = RccFixedHBaseline(env)
    while True:
        obs, _, term, trunc, _ = env.step(pol.predict(obs)[0])
        if term or trunc:
            break
    pr = env.process
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(pr.x * 1e3, -pr.s0 * 1e3, color="grey", label="raw edge (stock + burrs)")
    ax.plot(pr.x * 1e3, -pr.s * 1e3, label="after the pass, paper's fixed H")
    ax.axhline(0, color="k", lw=0.8, ls="--", label="commanded line")
    ax.set(xlabel="Xt along the edge [mm]", ylabel="material above the line [mm]", title="Deburring pass (part_seed 1)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "deburr_pass.png", dpi=120)
    plt.close(fig)


def figures(out: Path, P: RccParams, quick: bool) -> None:
    """The PNG analogues of the paper's figures (and stability_sweep.json), each group timed."""
    for name, fn in (("mechanism", lambda: mechanism_plots(out, P, quick)),
                     ("servo", lambda: servo_plots(out, P, quick)), ("contact", lambda: contact_plots(out, P)),
                     ("stability", lambda: stability_plots(out, P, quick)), ("fig6", lambda: fig6(out, P)),
                     ("deburr", lambda: deburr_plot(out))):
        t = time.perf_counter()
        fn()
        print(f"[{name}] {time.perf_counter() - t:.1f} s")


def meta(args: Args, out: Path, scorecards: dict, elapsed: float) -> dict:
    """table.json's ``meta``: the command, the run time, the reading, the figure files and the scorecards
    (the writer adds the summary and the slow rows skipped)."""
    command = "python -m eval.reproduce_kazerooni1988" + (" --quick" if args.quick else "")
    if args.sh_reading != Args.sh_reading:
        command += f" --sh-reading {args.sh_reading}"
    return dict(command=command, elapsed_s=round(elapsed, 1), sh_reading=args.sh_reading,
                figures=sorted(p.name for p in out.glob("*.png")), scorecards=scorecards)


def reproduce(args: Args) -> None:
    out = output_dir(args.out, "--out")
    P = RccParams(sh_reading=args.sh_reading)
    t0 = time.perf_counter()
    figures(out, P, args.quick)
    t = time.perf_counter()
    rows = claim_rows(F.CLAIMS, P, include_slow=not args.quick)
    skipped = [c.id for c in F.CLAIMS if c.slow and args.quick]
    scorecards = {r: F.sh_reading_scorecard(r) for r in SH_READINGS}
    print(f"[claims] {time.perf_counter() - t:.1f} s")
    elapsed = time.perf_counter() - t0
    text = write_table(out, rows, meta(args, out, scorecards, elapsed), skipped=skipped,
                       note=f"{elapsed:.0f} s; settings: impedance_envs/rcc/params.py, figures.py",
                       preamble=[f"Reading of Section VI's S/H sentences: `{P.sh_reading}` "
                                 "(impedance_envs/rcc/params.py)."],
                       sections=scorecard_section(scorecards))
    print(text, end="")
    print(f"wrote {out}/ in {time.perf_counter() - t0:.1f} s")


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, reproduce, argv, description=__doc__)


if __name__ == "__main__":
    main()
