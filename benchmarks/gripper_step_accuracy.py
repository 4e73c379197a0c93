"""Accuracy of the gripper envs' physics step at the corners of their object distributions, against LSODA.

    python -m benchmarks.gripper_step_accuracy [--envs grasp,transport,position] [--steps 20,25,40,50,100]
                                               [--contact-events off,on] [--rtol 1e-9]
                                               [--out out/gripper_step_accuracy.md]

For every corner (GripperGrasp-v0 / GripperTransport-v0: radius, mass, stiffness, damping at the ends of
their ranges and the largest and smallest target force; GripperTransport-v0 with the strongest, fastest arm
shake; GripperPosition-v0: start and target at the ends of theirs) and every action (the analog baseline,
i.e. the zero residual action, and two extreme gain actions: "stiff" a -> a_min, b and c x8, e, f at +max;
"soft" the opposite):

1. the env runs at a fine step (``FINE_STEP``, 5 us) over the window and its applied commands and gains of
   every agent period are recorded (``core.APPLIED``);
2. that input sequence is replayed open loop through the env's physics -- one
   :func:`impedance_envs.gripper.dynamics.advance` call per agent period with the commands held, as
   :mod:`impedance_envs.gripper.envs.kernel` calls it -- at each candidate step, and through LSODA at
   ``rtol`` (:func:`impedance_envs.gripper.reference.simulate_lsoda` with the same piecewise-constant inputs,
   restarted at each period, driver switches located as events);
3. compared: the peak contact force over the window as the env measures it (at its physics-step points) and
   the first-impact peak (Sec. IV) against LSODA's (5 us samples, refined by a parabola through the largest
   sample and its neighbours), relative to the LSODA peak; and the largest difference of the finger and ball
   positions at the env's step points (LSODA interpolated linearly between its 5 us samples).

Open-loop replay compares the integrators on identical inputs; the closed loop (the baseline schedule reacts
to the measured state: contact detection, the velocity-gain switch) would otherwise amplify any difference
into a different schedule. The window is short on purpose: GripperGrasp-v0 from the start to 20 ms after the
first impact (``--after``), GripperTransport-v0 20 ms, GripperPosition-v0 100 ms (noiseless). With the paper's a = -0.11
the analog baseline's static grip is linearly unstable on balls stiffer than about 5e3 N/m and limit-cycles with the
drivers at their limits; over a long window two integrations of such a grip separate like any two runs of a chaotic
system, which measures the chaos, not the integration error.

Column "rule": the envs' default, the per-object rule :func:`impedance_envs.gripper.envs.base.physics_step_for`
(h = min(h_max, 0.1/omega_contact), an integer number of steps per 1 ms period; h_max = 50 us, 10 us for
GripperPosition-v0); "rule<N>": the same rule with h_max = N us.

``--contact-events off,on`` replays every step twice, without and with ``GripperParams.contact_events`` (the
ball contacts' on/off located inside the step); the LSODA reference locates them as events either way and
samples the force just after each (``simulate_lsoda(event_samples=True)``), so that a damped ball's
touch-down force, its largest, is the reference peak.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

from impedance_envs._cli import UsageError, at_least, blame, output_dir, run_cli
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.envs.base import physics_step_for
from impedance_envs.gripper.envs.step_accuracy import (ENVS, FORCE_BOUND, GRID, POSITION_BOUND, compare,
                                                       record_inputs, replay)
from impedance_envs.gripper.reference import simulate_lsoda


@dataclass
class Args:
    """Accuracy of the gripper envs' physics step at the corners of their object distributions, against LSODA."""

    envs: str = "grasp,transport,position"
    """comma-separated: grasp, transport, position"""
    steps: str = "20,25,40,50,100,rule"
    """candidate steps [us], comma-separated; 'rule': the per-object rule of the envs (physics_step_for)"""
    actions: str = "baseline,stiff,soft"
    """comma-separated: baseline, stiff, soft"""
    contact_events: str = "off"
    """comma-separated: off, on (GripperParams.contact_events in the replay)"""
    rtol: float = 1e-9
    """rtol of the LSODA reference"""
    limit: Annotated[int, at_least(0)] = 0
    """first N corners per env only (0: all)"""
    after: float = 0.02
    """GripperGrasp-v0 window after the first impact [s]"""
    match: str = ""
    """only corners whose label contains this"""
    out: str = "out/gripper_step_accuracy.md"
    """the table (rewritten after every corner)"""


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, run, argv, description=__doc__)


def run(args: Args) -> None:
    unknown = sorted(set(args.envs.split(",")) - set(ENVS))
    if unknown:
        raise UsageError(f"--envs: unknown {', '.join(unknown)} (known: {', '.join(ENVS)})")
    with blame("--steps"):
        # "rule" / "rule<h_max us>": the per-object rule; else a fixed step [us]
        steps = [s if s == "rule" else (("rule", float(s[4:]) * 1e-6) if s.startswith("rule") else float(s) * 1e-6)
                 for s in args.steps.split(",")]
    modes = args.contact_events.split(",")
    bad = sorted(set(modes) - {"off", "on"})
    if bad or not modes:
        raise UsageError(f"--contact-events: unknown {', '.join(bad)} (known: off, on)")
    base_names = [h if isinstance(h, str) else (f"rule{h[1] * 1e6:g}" if isinstance(h, tuple) else f"{h * 1e6:g} us")
                  for h in steps]
    steps = [(h, m) for h in steps for m in modes]
    names = [f"{n} {m}" if len(modes) > 1 or m == "on" else n for n in base_names for m in modes]
    lines = ["| env | corner | action | window [ms] | peak F [N] | rule step [us] | "
             + " | ".join(f"{n}: peak % / FI % / pos um" for n in names) + " |",
             "|" + " --- |" * (6 + len(steps))]
    worst = {}
    output_dir(Path(args.out).parent, "--out")
    for env_name in args.envs.split(","):
        cls, corners, window = ENVS[env_name]
        cs = corners()
        if args.limit:
            cs = cs[: args.limit]
        for label, opts in cs:
            if args.match and args.match not in label:
                continue
            for kind in args.actions.split(","):
                t0 = time.perf_counter()
                x0, p, t, U, G, params, ball, win = record_inputs(cls, opts, kind, window, args.after)
                ref = simulate_lsoda(win, ball=ball, params=params, rtol=args.rtol, sample_interval=GRID,
                                     initial_state=x0, inputs=(t, U, G), event_samples=True)
                cells = []
                h_rule = physics_step_for(params, ball, 1e-3, max_step=cls.task_class.max_physics_step)
                for h_name in steps:
                    h, mode = h_name
                    if h == "rule":
                        h = h_rule
                    elif isinstance(h, tuple):
                        h = physics_step_for(params, ball, 1e-3, max_step=h[1])
                    pm = p.copy()
                    pm[dyn.P_CONTACT_EV] = 1.0 if mode == "on" else 0.0
                    run = replay(x0, pm, t, U, G, h, 1e-3)
                    if run is None:
                        cells.append("diverged")
                        for key in (h_name, (env_name, h_name)):
                            worst.setdefault(key, [0.0, 0.0, 0.0])[2] = math.inf
                        continue
                    c = compare(ref, run)
                    pk, fi = c.get("peak", 0.0), c.get("fi", 0.0)
                    for key in (h_name, (env_name, h_name)):
                        w = worst.setdefault(key, [0.0, 0.0, 0.0])
                        worst[key] = [max(w[0], pk), max(w[1], fi), max(w[2], c["pos"])]
                    flag = "" if max(pk, fi) <= FORCE_BOUND and c["pos"] <= POSITION_BOUND else " **X**"
                    cells.append(f"{pk * 100:.3f} / {fi * 100:.3f} / {c['pos'] * 1e6:.2f}{flag}")
                pkr = ref.contact_force.max() if ball is not None else 0.0
                line = (f"| {env_name} | {label} | {kind} | {win * 1e3:.0f} | {pkr:.2f} | {h_rule * 1e6:.2f} | "
                        + " | ".join(cells) + " |")
                lines.append(line)
                print(line, f"({time.perf_counter() - t0:.0f} s)", flush=True)
                Path(args.out).write_text("\n".join(lines) + "\n")
    lines.append("")

    def summary(what, key):
        return f"Worst {what} (peak %, first impact %, position um): " + "; ".join(
            f"{n}: {w[0] * 100:.3f} / {w[1] * 100:.3f} / {w[2] * 1e6:.2f}"
            for n, h in zip(names, steps, strict=True) if (w := worst.get(key(h))) is not None)

    for env_name in args.envs.split(","):
        lines.append(summary(f"of {env_name}", lambda h, e=env_name: (e, h)) + "\n")
    lines.append(summary("over all corners", lambda h: h))
    print("\n".join(lines[-len(args.envs.split(",")) - 1:]))
    Path(args.out).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
