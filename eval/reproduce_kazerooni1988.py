"""Reproduce the figures and numbers of H. Kazerooni, "Direct-Drive Active Compliant End Effector
(Active RCC)", IEEE J. Robotics Automat. 4(3), 1988.

    python -m eval.reproduce_kazerooni1988 [--out out/kazerooni1988] [--quick]

Writes PNG analogues of Figs. 9, 10/(3), 12, 14, 15, 16-17, 18, the stability sweep of Section V
(H against the environment stiffness E: the simulated boundary beside (12), (13), (14) and the exact
sampled-loop bound), the Fig. 6 frequency shaping, one deburring pass, and ``table.md`` /
``table.json``: each claim, the paper's value, the simulated value and the tolerance. Every number
comes from :mod:`impedance_envs.rcc` (the same functions the tests and the environments call).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from impedance_envs._cli import output_dir, run_cli
from impedance_envs.baselines.rcc import RccFixedHBaseline  # noqa: E402
from impedance_envs.rcc import control as C  # noqa: E402
from impedance_envs.rcc import model as M  # noqa: E402
from impedance_envs.rcc.envs import RccDeburrEnv  # noqa: E402
from impedance_envs.rcc.params import DEFAULT_PARAMS, IN_PER_LBF, INCH, LBF  # noqa: E402

P = DEFAULT_PARAMS
AXES = ("tangential (Xt)", "normal (Xn)")


@dataclass
class Args:
    out: str = "out/kazerooni1988"
    """directory for the PNGs and the table"""
    quick: bool = False
    """coarse sweeps (smoke run)"""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=Args.out, help="output directory")
    p.add_argument("--quick", action="store_true", help="coarse sweeps")
    return p


def parse_args(argv: list[str] | None = None) -> Args:
    a = build_parser().parse_args(argv)
    return Args(out=a.out, quick=a.quick)


class Table:
    def __init__(self):
        self.rows = []

    def add(self, claim, paper, sim, tol, ok, source):
        self.rows.append({"claim": claim, "paper": paper, "sim": sim, "tolerance": tol, "pass": bool(ok),
                          "source": source})

    def write(self, out: Path):
        lines = ["| claim | paper | simulation | tolerance | pass | source |", "|---|---|---|---|---|---|"]
        for r in self.rows:
            lines.append(f"| {r['claim']} | {r['paper']} | {r['sim']} | {r['tolerance']} | "
                         f"{'yes' if r['pass'] else 'NO'} | {r['source']} |")
        (out / "table.md").write_text("\n".join(lines) + "\n")
        (out / "table.json").write_text(json.dumps(self.rows, indent=1))
        print("\n".join(lines))


def _posed(p, d1, d4):
    m = M.build_model(p)
    d = mujoco.MjData(m)
    d.qpos[:] = M.qpos_from_motors(d1, d4, p)
    mujoco.mj_forward(m, d)
    return m, d


def _endpoint(m, d):
    return d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "endpoint")][:2].copy()


def mechanism(out: Path, T: Table, quick: bool):
    m, d = _posed(P, 0.0, 0.0)
    J0, M0 = M.mujoco_j0_m0(m, d)
    Ja = M.jacobian_a1(M.NOMINAL_THETA, P)
    Ma = M.mass_matrix_a2(M.NOMINAL_THETA, P)
    T.add("l5 from Watt's condition (4)", "(4)", f"{P.l5 / INCH:.3f} in", "-", True, "Sec. IV, eq. (4)")
    T.add("J0 at the nominal pose, MuJoCo vs (A1)", "diag(-l1, -(l4/l2) l5)",
          f"diag({J0[0, 0] / INCH:.4f}, {J0[1, 1] / INCH:.4f}) in/rad, max |diff| {np.max(np.abs(J0 - Ja)):.1e} m",
          "1e-9 rel", np.allclose(J0, Ja, rtol=1e-9, atol=1e-12), "(A1), Sec. IV")
    T.add("M0 at the nominal pose, MuJoCo vs (A2), diagonal", "diagonal",
          f"diag({M0[0, 0]:.4e}, {M0[1, 1]:.4e}) kg m^2, off-diag {abs(M0[0, 1]):.0e}", "1e-9 rel",
          np.allclose(M0, Ma, rtol=1e-9, atol=1e-14), "(A2), Sec. IV")
    e0 = _endpoint(m, d)
    _, d5 = _posed(P, 0.0, math.radians(5))
    dn = abs(_endpoint(m, d5)[1] - e0[1]) / INCH
    T.add("5 deg of theta4 moves the endpoint along Xn", "0.15 in", f"{dn:.4f} in", "0.002 in",
          abs(dn - 0.15) < 0.002, "Sec. IV")
    res = abs(Ja[1, 1]) * P.resolver_step / INCH
    T.add("endpoint resolution, 12-bit resolvers", "2.6e-3 in", f"{res:.2e} in", "2 %", abs(res / 2.6e-3 - 1) < 0.02,
          "Sec. II")
    # (3): straight line
    alphas = np.radians(np.linspace(-5, 5, 21))
    fig, ax = plt.subplots(figsize=(6, 4))
    for scale, style in ((1.0, "o"), (1.1, "s"), (1.2, "^")):
        p = P.replace(endpoint_length=scale * P.l5)
        mm, d0 = _posed(p, 0, 0)
        y0 = _endpoint(mm, d0)[1]
        sim = [(_endpoint(*_posed(p, a, 0))[1] - y0) / INCH for a in alphas]
        ax.plot(np.degrees(alphas), sim, style, label=f"MuJoCo, l5 = {scale:.1f} x eq. (4)")
        ax.plot(np.degrees(alphas), [M.straight_line_deviation_eq3(a, p) / INCH for a in alphas], "k-", lw=0.8)
        if scale == 1.0:
            watt_dev = max(abs(v) for v in sim)
    ax.set(xlabel="alpha = delta theta1 [deg]", ylabel="delta e (Xn) [in]", title="Eq. (3): Xn deviation (lines: (3))")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "eq3_straight_line.png", dpi=120)
    plt.close(fig)
    T.add("endpoint stays on Xt for +-5 deg of theta1 when (4) holds", "delta e = 0 (eq. 3)",
          f"max |delta e| = {watt_dev:.1e} in (4th order)", "1e-5 in", watt_dev < 1e-5, "Sec. IV, eqs. (3)-(4)")
    # Fig. 9: manipulability
    n = 11 if quick else 21
    degs = np.linspace(-5, 5, n)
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
    ax.set(xlabel="d theta1 [deg]", ylabel="d theta4 [deg]", zlabel="omega_d", title="Fig. 9: dynamic manipulability (2)")
    fig.tight_layout()
    fig.savefig(out / "fig09_manipulability.png", dpi=120)
    plt.close(fig)
    var = np.ptp(W) / W[n // 2, n // 2]
    T.add("dynamic manipulability smooth near nominal (Fig. 9)", "smooth, minimum rate of change",
          f"varies {100 * var:.2f} % over +-5 deg; minimum at the nominal pose: {W.min() == W[n // 2, n // 2]}",
          "< 1 %", var < 0.01, "Sec. IV, eq. (2)")


def servo(out: Path, T: Table, quick: bool):
    g = C.design_gains(P)
    f = np.geomspace(0.1, 100, 400)
    w = 2 * np.pi * f
    f_meas = [0.5, 2, 5, 10, 15] if quick else [0.25, 0.5, 1, 2, 3, 5, 7, 10, 15, 20]
    h = (P.paper_tangential_compensator, P.paper_normal_compensator)
    curves = {}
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
                r = C.measure_response(P, axis, fm, "G" if kind == "G" else "S", h=h if kind == "A" else (0.0, 0.0),
                                       periods=per, settle_periods=1)
                meas.append(abs(r) if kind == "G" else abs(r) / IN_PER_LBF)
            curves[(kind, axis)] = (f_meas, meas)
            axs[axis].loglog(f, y, "k-", label=label)
            axs[axis].loglog(f_meas, meas, "o", label="MuJoCo + controller (measured)")
            axs[axis].axvline(15, color="grey", ls=":")
            axs[axis].set(xlabel="frequency [Hz]", title=AXES[axis])
            axs[axis].legend()
        name = {"G": "fig12_position_G", "S": "fig14_sensitivity_S", "A": "fig15_admittance"}[kind]
        fig.suptitle({"G": "Fig. 12: position transfer function G", "S": "Fig. 14: sensitivity S",
                      "A": "Fig. 15: endpoint admittance with the paper's H"}[kind])
        fig.tight_layout()
        fig.savefig(out / f"{name}.png", dpi=120)
        plt.close(fig)
    for axis in (0, 1):
        Gr, _, _ = C.transfer_functions(g, w, axis)
        bw = f[np.argmax(np.abs(Gr) < 1 / math.sqrt(2))]
        T.add(f"bandwidth of G, {AXES[axis]}", "15 Hz", f"{bw:.1f} Hz (-3 dB, model)", ">= 15 Hz", bw >= 15.0,
              "Abstract, Sec. II, Fig. 12")
    for axis, paper in ((0, 0.7), (1, 0.197)):
        s_low = abs(C.measure_response(P, axis, 0.25, "S", periods=2, settle_periods=1)) / IN_PER_LBF
        T.add(f"S within its band, {AXES[axis]} (our reading)", f"{paper} in/lbf", f"{s_low:.3f} in/lbf at 0.25 Hz",
              "2 %", abs(s_low / paper - 1) < 0.02, "Sec. VI-A, Fig. 14")
    for axis, paper in ((0, 0.71), (1, 0.391)):
        a_low = abs(C.measure_response(P, axis, 0.5, "S", h=h, periods=3, settle_periods=1)) / IN_PER_LBF
        T.add(f"S + H within the band, {AXES[axis]} (our reading)", f"{paper} in/lbf (printed: 0.7 / 0.39)",
              f"{a_low:.3f} in/lbf at 0.5 Hz", "3 %", abs(a_low / paper - 1) < 0.03, "Sec. VI-B1, Fig. 15")


def contact(out: Path, T: Table):
    g = C.design_gains(P)
    # H from the design rule (S + H)^-1 = K of Figs. 16-17 (rigid wall)
    h = (C.compensator_for_force(g, 0, 1.0, P.fig16_tangential_stiffness),
         C.compensator_for_force(g, 1, 1.0, P.fig16_normal_stiffness))
    E, X0 = 1.0e4, 0.5 * INCH
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    for k, (axis, paper) in enumerate(((1, 2.0), (0, 0.16))):
        out_run = C.contact_run(P, E, h[axis], axis, duration=1.5, other_h=h[1 - axis],
                                command=lambda t: X0 * min(t / 0.5, 1.0))
        F = out_run["F"] / LBF
        axs[k].plot(out_run["t"], F[:, 1], label="F along Xn")
        axs[k].plot(out_run["t"], F[:, 0], label="F along Xt")
        axs[k].set(xlabel="time [s]", ylabel="force [lbf]",
                   title=f"Fig. {16 if axis == 1 else 17}: 0.5 in beyond the edge along {'Xn' if axis else 'Xt'}")
        axs[k].legend()
        final, other = F[-1, axis], np.max(np.abs(F[:, 1 - axis]))
        T.add(f"Fig. {16 if axis == 1 else 17}: force along {'Xn' if axis else 'Xt'} "
              f"(K{'n' if axis else 't'} = {'4.0' if axis else '0.32'} lb/in)",
              f"{paper} lbf", f"{final:.3f} lbf with E = 1e4 N/m; (6): "
              f"{C.contact_force_static(g, axis, h[axis], X0, E) / LBF:.3f}; (10) rigid: "
              f"{C.contact_force_eq10(g, axis, h[axis], X0) / LBF:.2f}",
              "8 % (finite wall)", abs(final / paper - 1) < 0.08, "Sec. VI-B2, eqs. (6), (10)")
        T.add(f"Fig. {16 if axis == 1 else 17}: force along the other axis", "0", f"max {other:.4f} lbf",
              "one sensor count (2.2e-3 lbf)", other <= 2.2e-3 + 1e-9, "Sec. VI-B2")
    fig.tight_layout()
    fig.savefig(out / "fig16_17_contact_forces.png", dpi=120)
    plt.close(fig)
    # Fig. 18
    sim = C.RccSim(P)
    t, q1, q4, viol = [], [], [], 0.0
    for k in range(600):
        sim.tick(2e-3 if 100 <= k < 400 else 0.0, 0.0, P.paper_tangential_compensator, P.paper_normal_compensator)
        t.append(sim.time)
        q1.append(90 + math.degrees(sim.data.qpos[0]))
        q4.append(180 + math.degrees(sim.data.qpos[2]))
        viol = max(viol, sim.closure_violation())
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(t, q1, label="theta1")
    ax.plot(t, q4, label="theta4")
    ax.set(xlabel="time [s]", ylabel="angle [deg]", title="Fig. 18: step on theta1 (2 mm along Xt)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig18_uncoupled_motion.png", dpi=120)
    plt.close(fig)
    dev = max(abs(v - 180) for v in q4)
    T.add("Fig. 18: theta4 during a step on theta1", "stays at 180 deg", f"max deviation {dev:.4f} deg", "0.02 deg",
          dev < 0.02, "Sec. VI-B3")
    T.add("loop closure (connect equality) violation during Fig. 18", "-", f"{viol:.1e} m", "1e-6 m", viol < 1e-6,
          "MuJoCo model")


def stability(out: Path, T: Table, quick: bool):
    g = C.design_gains(P)
    Es = np.geomspace(1e3, 3e5, 6 if quick else 12)
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    rows = {}
    for axis in (0, 1):
        sim_b = [C.stability_boundary(P, E, axis, h_hi=0.1, iterations=7 if quick else 10) for E in Es]
        exact = [C.bound_sampled(g, axis, E) for E in Es]
        b13 = [C.bound_eq13(g, axis, E) for E in Es]
        b14 = [C.bound_eq14(g, axis, E) for E in Es]
        b12 = C.bound_eq12(g, axis)
        ax = axs[axis]
        ax.loglog(Es, np.array(sim_b) / IN_PER_LBF, "o", ms=7, label="simulated boundary (MuJoCo)")
        ax.loglog(Es, np.array(exact) / IN_PER_LBF, "k-", label="exact sampled-loop bound")
        ax.loglog(Es, np.array(b13) / IN_PER_LBF, "--", label="(13) / (8): |HG| < |S + 1/E|, all w")
        ax.loglog(Es, np.array(b14) / IN_PER_LBF, ":", label="(14): |H| < S + 1/E in band")
        ax.axhline(b12 / IN_PER_LBF, color="grey", lw=0.8, label="(12): H < S (rigid)")
        ph = (P.paper_tangential_compensator, P.paper_normal_compensator)[axis]
        ax.axhline(ph / IN_PER_LBF, color="r", lw=0.8, label="paper's H")
        ax.set(xlabel="environment stiffness E [N/m]", ylabel="largest stable H [in/lbf]", title=AXES[axis])
        ax.legend(fontsize=7)
        rows[axis] = (sim_b, exact, b13, b14)
    fig.suptitle("Section V: stability of contact against a spring wall, constant H")
    fig.tight_layout()
    fig.savefig(out / "stability_sweep.png", dpi=120)
    plt.close(fig)
    with open(out / "stability_sweep.json", "w") as fh:
        json.dump({"E": Es.tolist(), **{AXES[a]: {"sim": r[0], "sampled": r[1], "eq13": r[2], "eq14": r[3]}
                                       for a, r in rows.items()}}, fh, indent=1)
    for axis in (0, 1):
        sim_b, exact, b13, b14 = rows[axis]
        err = max(abs(s / e - 1) for s, e in zip(sim_b, exact))
        # near the boundary the oscillation decays so slowly that the finite run calls it unstable:
        # the simulated boundary sits up to ~16 % below the exact one where two modes cross
        tol = 0.2 if not quick else 0.25
        T.add(f"simulated stability boundary vs exact sampled loop, {AXES[axis]}", "(not in paper)",
              f"max rel. difference {100 * err:.1f} % over E = 1e3..3e5 N/m", f"{100 * tol:.0f} %",
              err < tol, "Sec. V")
        suff = all(b < s for b, s in zip(b13, sim_b))
        T.add(f"(13) is sufficient (below the simulated boundary), {AXES[axis]}", "sufficient condition",
              f"{'yes' if suff else 'no'}; (13)/boundary = {min(b / s for b, s in zip(b13, sim_b)):.2f}"
              f"..{max(b / s for b, s in zip(b13, sim_b)):.2f}", "-", suff, "Sec. V, eqs. (8), (13)")
        over = max(b / s for b, s in zip(b14, sim_b))
        T.add(f"(14) against the simulated boundary, {AXES[axis]}", "approximation (G ~ 1)",
              f"(14)/boundary up to {over:.2f} (> 1: (14) not sufficient at that E)", "-", True, "Sec. V, eq. (14)")
    ok = C.contact_is_stable(P, 1e5, P.paper_normal_compensator, axis=1)
    T.add("paper's H_n = 0.194 in/lbf, below (12) H < S_n = 0.197, stable against E = 1e5 N/m", "stable",
          "stable" if ok else "unstable", "-", ok, "Sec. VI-B1, eq. (12)")


def fig6(out: Path):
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


def deburr(out: Path, T: Table):
    env = RccDeburrEnv()
    obs, _ = env.reset(options={"part_seed": 1})
    pol = RccFixedHBaseline(env)
    while True:
        obs, _, term, trunc, info = env.step(pol.predict(obs)[0])
        if term or trunc:
            break
    pr = env.process
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(pr.x * 1e3, -pr.s0 * 1e3, color="grey", label="raw edge (stock + burrs)")
    ax.plot(pr.x * 1e3, -pr.s * 1e3, label="after the pass, paper's fixed H")
    ax.axhline(0, color="k", lw=0.8, ls="--", label="commanded line")
    ax.fill_between(pr.x * 1e3, -env.dp.tolerance * 1e3, env.dp.tolerance * 1e3, color="green", alpha=0.2,
                    label="tolerance")
    ax.set(xlabel="Xt along the edge [mm]", ylabel="material above the line [mm]", title="Deburring pass (part_seed 1)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "deburr_pass.png", dpi=120)
    plt.close(fig)
    m = info["metrics"]
    T.add("deburring pass, paper's fixed H (part_seed 1)", "(no numbers in the paper)",
          f"max error {m['surface_error_max']:.3f} mm, rms {m['surface_error_rms']:.3f} mm, "
          f"{100 * m['within_tolerance']:.0f} % within 0.07 mm, stalls {m['stalls']}", "-", True, "Sec. III, Fig. 5")


def reproduce(args: Args) -> None:
    out = output_dir(args.out, "--out")
    T = Table()
    t0 = time.perf_counter()
    for name, fn in (("mechanism", lambda: mechanism(out, T, args.quick)), ("servo", lambda: servo(out, T, args.quick)),
                     ("contact", lambda: contact(out, T)), ("stability", lambda: stability(out, T, args.quick)),
                     ("fig6", lambda: fig6(out)), ("deburr", lambda: deburr(out, T))):
        t = time.perf_counter()
        fn()
        print(f"[{name}] {time.perf_counter() - t:.1f} s")
    T.write(out)
    print(f"wrote {out}/ in {time.perf_counter() - t0:.1f} s")



def main(argv: list[str] | None = None) -> None:
    run_cli(build_parser(), lambda a: reproduce(Args(out=a.out, quick=a.quick)), argv)


if __name__ == "__main__":
    main()
