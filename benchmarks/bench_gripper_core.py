"""Speed and accuracy of the compiled gripper core on the Fig. 5 closure (Brown 1985, Sec. IV).

    python -m benchmarks.bench_gripper_core [--repeat 5] [--json out/bench_core.json]

Prints simulated seconds per wall second of ``simulate`` (compiled fixed-step RK4) and the speed ratio against
plain scipy: ``solve_ivp(method="LSODA")`` on the same equations run by the Python interpreter
(:func:`~impedance_envs.gripper.reference.simulate_lsoda` with ``interpreted=True``: the derivative, the
switching functions and the mode logic of the listing's current device interpreted; LSODA restarted at each
driver and contact switch, which the hybrid device needs to be the same model: LSODA on the bare derivative
integrates another system, a slew deficit that is not held at 0 while a motor tracks, and stalls in it,
t = 7.8 ms of 0.25 s in 30 s at rtol 1e-3). "Matched accuracy": the loosest scipy rtol (1e-3 ... 1e-8) whose
peak-force error is no larger than the RK4 run's; also reported against the loosest rtol within a 0.5 %
peak-force error (``TOLERANCE``, the accuracy the core must reach). Beside it, the same LSODA on the compiled
functions (``interpreted=False``, the reference of the tests), a stronger baseline than plain scipy. The
reference is LSODA at rtol 1e-10 on the compiled functions. A benchmark, not a test: numbers depend on the
machine. Writes ``--json`` (with the machine and the load average) and a plot beside it, ``<json stem>.png``;
``python -m benchmarks.readme_tables`` renders the README's table from the JSON.
"""

from __future__ import annotations

import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np

from benchmarks.common import checked_json_path, command_line, cpu_model, load_average, pyplot, write_results
from impedance_envs._cli import at_least, run_cli
from impedance_envs.gripper import Ball, Gains, GripperParams, simulate
from impedance_envs.gripper.reference import simulate_lsoda

BALL = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)
PARAMS = GripperParams()  # the paper's device: App. B's current model, 10 us differentiators
DURATION = 0.25
TOLERANCE = 0.005  # the accuracy target of the core: <= 0.5 % error on the peak contact force


def scipy_lsoda(gains: Gains, rtol: float, interpreted: bool = True) -> tuple[float, np.ndarray, int]:
    """LSODA (the reference algorithm, :func:`simulate_lsoda`) at ``rtol``, interpreted (plain scipy) or on the
    compiled functions; returns (wall seconds, peak contact forces, derivative evaluations)."""
    t0 = time.perf_counter()
    r = simulate_lsoda(DURATION, gains, BALL, (0.0, 0.0), PARAMS, rtol=rtol, interpreted=interpreted)
    return time.perf_counter() - t0, r.contact_force.max(axis=0), int(r.steps)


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
        scipy_rows, compiled_rows = [], []
        for rtol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
            for interpreted, name, into in ((True, "plain scipy LSODA", scipy_rows),
                                            (False, "LSODA on the compiled functions", compiled_rows)):
                wall, peaks, nfev = scipy_lsoda(gains, rtol, interpreted)
                into.append(dict(case=label, solver=f"{name}, rtol {rtol:g}", wall_s=wall, sim_per_wall=DURATION / wall,
                                 peak_error=float(np.max(np.abs(peaks / truth - 1))), evaluations=nfev))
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
            for prefix, ref_rows in (("vs_scipy", scipy_rows), ("vs_compiled_lsoda", compiled_rows)):
                for key, target in ((f"{prefix}_matched", err), (f"{prefix}_0.5%", TOLERANCE)):
                    ok = [r for r in ref_rows if r["peak_error"] <= target]
                    if ok:
                        row[key] = ok[0]["wall_s"] / wall
                        row[key + "_rtol"] = ok[0]["solver"].split()[-1]
            rows.append(row)
        rows.extend(scipy_rows + compiled_rows)

    def ratio(r, key):
        return f"{r[key]:.0f}x (rtol {r[key + '_rtol']})" if key in r else ""

    print(f"machine: {cpu_model()}, python {platform.python_version()}")
    print(f"{'case':22s} {'solver':44s} {'wall [s]':>9s} {'sim s/wall s':>12s} {'peak err':>9s} "
          f"{'vs scipy matched':>22s} {'vs scipy @0.5%':>20s} {'vs compiled LSODA matched':>26s}")
    for r in rows:
        print(f"{r['case']:22s} {r['solver']:44s} {r['wall_s']:9.4f} {r['sim_per_wall']:12.2f} "
              f"{100 * r['peak_error']:8.4f}% {ratio(r, 'vs_scipy_matched'):>22s} {ratio(r, 'vs_scipy_0.5%'):>20s} "
              f"{ratio(r, 'vs_compiled_lsoda_matched'):>26s}")
    write_results(json_path, command_line("benchmarks.bench_gripper_core", argv), load0, rows)
    plot(rows, json_path.with_suffix(".png"))
    print(f"wrote {json_path} and {json_path.with_suffix('.png')}")


def plot(rows: list[dict], path: Path) -> None:
    """Simulated seconds per wall second against the peak-force error, per case: the RK4 steps and the scipy
    rtols (speed and accuracy in one picture)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, case in enumerate(dict.fromkeys(r["case"] for r in rows)):
        for solver, marker in (("compiled RK4", "o-"), ("plain scipy", "s--"), ("LSODA on the compiled", "^:")):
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
