"""Speed and accuracy of the compiled gripper core on the Fig. 5 closure (Brown 1985, Sec. IV).

    python -m benchmarks.bench_gripper_core [--repeat 5] [--json out/bench_core.json]

Prints simulated seconds per wall second of ``simulate`` (compiled fixed-step RK4) and the speed ratio against
a plain scipy ``solve_ivp(method="LSODA")`` integration of the same equations at matched accuracy: the same
derivative source run by the Python interpreter (``dynamics.derivative.py_func``). "Matched accuracy": the
loosest scipy rtol (1e-3 ... 1e-8) whose peak-force error is no larger than the RK4 run's; also reported against the
loosest rtol within a 0.5 % peak-force error (``TOLERANCE``, the accuracy the core must reach). The reference is LSODA
at rtol 1e-10 on the compiled derivative. A benchmark, not a test: numbers depend on the machine. Writes
``--json`` (with the machine and the load average) and a plot beside it, ``<json stem>.png``; ``python -m
benchmarks.readme_tables`` renders the README's table from the JSON.
"""

from __future__ import annotations

import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
from scipy.integrate import solve_ivp

from benchmarks.common import checked_json_path, command_line, cpu_model, load_average, pyplot, write_results
from impedance_envs._cli import at_least, run_cli
from impedance_envs.gripper import Ball, Gains, GripperParams, simulate
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.reference import simulate_lsoda

BALL = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)
PARAMS = GripperParams(differentiator_tau=1e-5, current_loop_tau=1e-5)
DURATION = 0.25
TOLERANCE = 0.005  # the accuracy target of the core: <= 0.5 % error on the peak contact force


def plain_scipy(gains: Gains, rtol: float) -> tuple[float, np.ndarray]:
    """solve_ivp/LSODA on the interpreted derivative; returns (wall seconds, peak contact forces)."""
    p = dyn.pack_params(PARAMS, BALL)
    g = gains.to_array()
    f = dyn.derivative.py_func
    rg = PARAMS.pinion_radius
    scale = np.array([1e-2, 1.0, 1e-2 / rg, 1.0 / rg] * 2 + [1e-2, 1.0] + [1e-2, 1.0] * 3 + [1.0] * 4)

    def fun(t, x):
        dx = np.empty(dyn.N_STATE)
        f(t, x, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, g, p, dx)
        return dx

    times = np.arange(0.0, DURATION, 1e-5)
    t0 = time.perf_counter()
    sol = solve_ivp(fun, (0.0, DURATION), dyn.initial_state(PARAMS, BALL), method="LSODA", t_eval=times,
                    rtol=rtol, atol=rtol * scale)
    wall = time.perf_counter() - t0
    x = sol.y
    left = np.maximum((x[0] - x[8] + BALL.radius > 0) * ((x[0] - x[8] + BALL.radius) * BALL.stiffness
                                                          + (x[1] - x[9]) * BALL.damping), 0)
    right = np.maximum((x[8] + BALL.radius - x[4] > 0) * ((x[8] + BALL.radius - x[4]) * BALL.stiffness
                                                           + (x[9] - x[5]) * BALL.damping), 0)
    return wall, np.array([left.max(), right.max()])


def best_time(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


@dataclass
class Args:
    """Speed and accuracy of the compiled gripper core on the Fig. 5 closure (Brown 1985, Sec. IV)."""

    repeat: Annotated[int, at_least(1)] = 5
    """timing repeats (the best is reported)"""
    json: Path = Path("out/bench_core.json")
    """the results; the plot (simulated s per wall s against peak-force error) goes beside it as .png"""


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, lambda args: bench(args, argv), argv, description=__doc__)


def bench(args: Args, argv: list[str] | None = None) -> None:
    json_path = checked_json_path(args.json)
    load0 = load_average()
    default_step = getattr(sys.modules[simulate.__module__], "DEFAULT_STEP", None)  # simulate's step=None
    rows = []
    for label, gains in [("Fig. 5a (a = 0)", Gains(a=0.0, b=14.95, c=500.0)),
                         ("Fig. 5b (a = -0.11)", Gains(a=-0.11, b=14.95, c=500.0))]:
        truth = simulate_lsoda(DURATION, gains, BALL, (0.0, 0.0), PARAMS, rtol=1e-10).contact_force.max(axis=0)
        scipy_rows = []
        for rtol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
            wall, peaks = plain_scipy(gains, rtol)
            scipy_rows.append(dict(case=label, solver=f"plain scipy LSODA, rtol {rtol:g}", wall_s=wall,
                                   sim_per_wall=DURATION / wall, peak_error=float(np.max(np.abs(peaks / truth - 1)))))
        for step in (5e-6, 1e-5, 2e-5):
            simulate(DURATION, gains, BALL, (0.0, 0.0), PARAMS, step=step)  # compile / warm up
            wall = best_time(lambda g=gains, h=step: simulate(DURATION, g, BALL, (0.0, 0.0), PARAMS, step=h),
                             args.repeat)
            peaks = simulate(DURATION, gains, BALL, (0.0, 0.0), PARAMS, step=step).contact_force.max(axis=0)
            err = float(np.max(np.abs(peaks / truth - 1)))
            row = dict(case=label, solver=f"compiled RK4, h = {step * 1e6:g} us", step_s=step,
                       default_step=step == default_step, wall_s=wall, sim_per_wall=DURATION / wall, peak_error=err)
            # scipy at matched accuracy: the loosest rtol that is at least as accurate as this run; and at the
            # 0.5 % accuracy target
            for key, target in (("vs_scipy_matched", err), ("vs_scipy_0.5%", TOLERANCE)):
                ok = [r for r in scipy_rows if r["peak_error"] <= target]
                if ok:
                    row[key] = ok[0]["wall_s"] / wall
                    row[key + "_rtol"] = ok[0]["solver"].split()[-1]
            rows.append(row)
        rows.extend(scipy_rows)

    print(f"machine: {cpu_model()}, python {platform.python_version()}")
    print(f"{'case':22s} {'solver':34s} {'wall [s]':>9s} {'sim s/wall s':>12s} {'peak err':>9s} "
          f"{'vs scipy matched':>22s} {'vs scipy @0.5%':>20s}")
    for r in rows:
        m = f"{r['vs_scipy_matched']:.0f}x (rtol {r['vs_scipy_matched_rtol']})" if "vs_scipy_matched" in r else ""
        c = f"{r['vs_scipy_0.5%']:.0f}x (rtol {r['vs_scipy_0.5%_rtol']})" if "vs_scipy_0.5%" in r else ""
        print(f"{r['case']:22s} {r['solver']:34s} {r['wall_s']:9.4f} {r['sim_per_wall']:12.2f} "
              f"{100 * r['peak_error']:8.4f}% {m:>22s} {c:>20s}")
    write_results(json_path, command_line("benchmarks.bench_gripper_core", argv), load0, rows)
    plot(rows, json_path.with_suffix(".png"))
    print(f"wrote {json_path} and {json_path.with_suffix('.png')}")


def plot(rows: list[dict], path: Path) -> None:
    """Simulated seconds per wall second against the peak-force error, per case: the RK4 steps and the scipy
    rtols (speed and accuracy in one picture)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, case in enumerate(dict.fromkeys(r["case"] for r in rows)):
        for solver, marker in (("compiled RK4", "o-"), ("plain scipy", "s--")):
            rs = [r for r in rows if r["case"] == case and r["solver"].startswith(solver)]
            ax.plot([max(r["peak_error"], 1e-9) * 100 for r in rs], [r["sim_per_wall"] for r in rs], marker,
                    color=f"C{i}", label=f"{case}, {solver}")
            for r in rs:
                ax.annotate(r["solver"].split(",")[-1].strip(), (max(r["peak_error"], 1e-9) * 100, r["sim_per_wall"]),
                            fontsize=6, textcoords="offset points", xytext=(3, 3))
    ax.axvline(TOLERANCE * 100, color="k", ls=":", lw=1, label="0.5 % target")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("peak contact force error against LSODA rtol 1e-10 [%]")
    ax.set_ylabel("simulated s / wall s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Gripper core, Fig. 5 closure (0.25 s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
