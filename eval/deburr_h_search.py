"""Search for the best constant compensator H on RccDeburr-v0 and compare it with the paper's fixed H.

    python -m eval.deburr_h_search                      # ~10 min on one core; writes out/deburr_h_search/
    python -m eval.deburr_h_search --n-train 8 --n-test 8   # quick

A grid over constant (H_n, H_t) (no low-pass: corner 200 Hz, as the paper's fixed H) is played on a
fixed set of training parts (``reset(options={"part_seed": k})``, k = train_seed ...); the best grid
point maximizes the success rate (``info["metrics"]["success"]``: completed, no stall, >= 95 % of
the edge within 0.07 mm), ties broken by the mean fraction within tolerance. The best H and the
paper's fixed H (:class:`~impedance_envs.baselines.RccFixedHBaseline`) are then played on held-out
parts (k = test_seed ...). The per-part best grid point on the training parts (an oracle that knows
the part) bounds what an adaptive schedule of constant-per-part H could reach. Deterministic: the
parts are fixed by their seeds and the env has no other randomness.

Writes ``results.json`` (grid, per-part rows, summary) and ``table.md``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Annotated

import numpy as np

from impedance_envs._cli import at_least, output_dir, run_cli
from impedance_envs.baselines import RccFixedHBaseline
from impedance_envs.rcc.envs import RccDeburrEnv

H_N_FRACTIONS = (0.0, 0.1, 0.2, 0.3, 0.35, 0.4, 0.45, 0.5, 0.6, 0.7, 0.8, 1.0)  # of the projected bound
H_T_VALUES = (0.0, 5.71e-5, 1.0e-3)  # [m/N]: none, the paper's 0.01 in/lbf, 0.18 in/lbf
CORNER_HZ = 200.0


def play(env: RccDeburrEnv, action: np.ndarray, part_seed: int) -> dict:
    """One pass with a constant action on part ``part_seed``; the episode's metrics."""
    env.reset(seed=0, options={"part_seed": int(part_seed)})
    while True:
        _, _, term, trunc, info = env.step(action)
        if term or trunc:
            return info["metrics"]


def score(env: RccDeburrEnv, action: np.ndarray, seeds) -> dict:
    rows = [play(env, action, s) for s in seeds]
    return {"success_rate": float(np.mean([r["success"] for r in rows])),
            "within_tolerance": float(np.mean([r["within_tolerance"] for r in rows])),
            "max_error_median_mm": float(np.median([r["surface_error_max"] for r in rows])),
            "rms_normal_force": float(np.mean([r["rms_normal_force"] for r in rows])),
            "peak_normal_force": float(np.max([r["peak_normal_force"] for r in rows])),
            "stalls": int(sum(r["stalls"] for r in rows)), "diverged": int(sum(r["diverged"] for r in rows)),
            "per_part_success": [bool(r["success"]) for r in rows],
            "per_part_within": [float(r["within_tolerance"]) for r in rows]}


def fixed_h_action(env: RccDeburrEnv) -> np.ndarray:
    return RccFixedHBaseline(env).predict(np.zeros(12, np.float32))[0]


def grid_actions(env: RccDeburrEnv):
    for fn in H_N_FRACTIONS:
        for h_t in H_T_VALUES:
            h_n = fn * env.h_max[0]
            yield (h_n, h_t), env.h_to_action(h_n, h_t, CORNER_HZ)


@dataclass
class Args:
    """Search for the best constant compensator H on RccDeburr-v0 and compare it with the paper's fixed H."""

    n_train: Annotated[int, at_least(1)] = 32
    """training parts (part seeds train-seed ...)"""
    n_test: Annotated[int, at_least(1)] = 96
    """held-out parts (part seeds test-seed ...)"""
    train_seed: Annotated[int, at_least(0)] = 1000
    """first training part seed"""
    test_seed: Annotated[int, at_least(0)] = 2000
    """first held-out part seed"""
    out: str = "out/deburr_h_search"
    """output directory (results.json, table.md)"""


def main(argv: list[str] | None = None) -> dict:
    return run_cli(Args, search, argv, description=__doc__)


def search(args: Args) -> dict:
    path = output_dir(args.out, "--out")
    env = RccDeburrEnv()
    train = list(range(args.train_seed, args.train_seed + args.n_train))
    test = list(range(args.test_seed, args.test_seed + args.n_test))

    grid = []
    for (h_n, h_t), a in grid_actions(env):
        s = score(env, a, train)
        grid.append({"h_n": h_n, "h_t": h_t, **s})
        print(f"H_n = {h_n:.3e}  H_t = {h_t:.2e} m/N: success {s['success_rate']:.3f}, within "
              f"{s['within_tolerance']:.3f}, max error (median) {s['max_error_median_mm']:.3f} mm, "
              f"rms Fn {s['rms_normal_force']:.2f} N", flush=True)
    best = max(grid, key=lambda g: (g["success_rate"], g["within_tolerance"]))
    oracle = float(np.mean(np.any(np.array([g["per_part_success"] for g in grid]), axis=0)))

    a_fix = fixed_h_action(env)
    h_fix = env.action_to_h(a_fix)[:2]
    a_best = env.h_to_action(best["h_n"], best["h_t"], CORNER_HZ)
    out = {"train_seeds": train, "test_seeds": test, "grid": grid,
           "best": {"h_n": best["h_n"], "h_t": best["h_t"]}, "fixed": {"h_n": h_fix[0], "h_t": h_fix[1]},
           "train": {"fixed": score(env, a_fix, train),
                     "best": {k: v for k, v in best.items() if k not in ("h_n", "h_t")},
                     "oracle_success_rate": oracle},
           "test": {"fixed": score(env, a_fix, test), "best": score(env, a_best, test)}}

    lines = ["| policy | H_n [m/N] | H_t [m/N] | parts | success | within tol. (mean) | max error median [mm] "
             "| rms Fn [N] |",
             "|---|---|---|---|---|---|---|---|"]
    for split, seeds in (("train", train), ("test", test)):
        for name, h in (("paper's fixed H", h_fix), ("best constant H", (best["h_n"], best["h_t"]))):
            r = out[split]["fixed" if name.startswith("paper") else "best"]
            lines.append(f"| {name} ({split}) | {h[0]:.3e} | {h[1]:.2e} | {len(seeds)} "
                         f"(seeds {seeds[0]}-{seeds[-1]}) | "
                         f"{r['success_rate']:.3f} | {r['within_tolerance']:.3f} | {r['max_error_median_mm']:.3f} | "
                         f"{r['rms_normal_force']:.2f} |")
    lines.append(f"| per-part best grid H (train, oracle) | - | - | {len(train)} | {oracle:.3f} | - | - | - |")
    table = "\n".join(lines)
    print(table)
    (path / "results.json").write_text(json.dumps(out, indent=1))
    (path / "table.md").write_text(table + "\n")
    return out


if __name__ == "__main__":
    main()
