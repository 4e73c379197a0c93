"""Copy a finished run into ``agents/zoo/<env-slug>/``: the model, its normalization, and how it was made.

    python -m agents.ship runs/grasp_ppo_s0 --model best

Writes ``model.zip``, ``model_vecnormalize.pkl``, ``config.yaml`` (what ``agents.policies.load_agent`` and
``eval.compare`` read), ``command.txt`` (the exact training command), ``versions.yaml`` and ``timing.txt``.
The eval report is then written into ``<zoo dir>/report`` by ``eval.compare --out``, and
``python -m agents.ship --readme <zoo dir> --eval-command "..."`` writes the zoo README from it.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import yaml
import tyro

from impedance_envs._cli import UsageError, output_dir, run_cli


def write_readme(dest: Path, eval_command: str) -> None:
    """``dest/README.md``: how the agent was trained and evaluated, and its verdict from ``report/results.json``."""
    results = json.loads((dest / "report" / "results.json").read_text())
    ref = results["reference"]
    lines = [f"# {results['env']}: shipped agent", "", "Trained with (`command.txt`):", "", "```",
             *[ln for ln in (dest / "command.txt").read_text().splitlines() if not ln.startswith("#")], "```", ""]
    if (dest / "timing.txt").exists():
        lines += [f"Training time: {(dest / 'timing.txt').read_text().strip()} (2 shared cores).", ""]
    lines += ["Evaluated with:", "", "```", eval_command, "```", "",
              f"{results['n_episodes']} episodes ({results['objects_source']}); mean [95 % interval]:", "",
              "| metric | " + " | ".join(results["policies"]) + f" | agent - {ref} (paired) |",
              "|---|" + "---|" * (len(results["policies"]) + 1)]
    agent = next((k for k, v in results["policies"].items() if v["kind"] == "agent"), None)
    crit = [m for v in (results.get("verdict_vs_reference") or {}).values() for m in v["checks"]][:3]
    for m in dict.fromkeys(crit + ["first_impact_ratio", "success", "chatter"]):
        if m not in results["metric_names"]:
            continue
        cells = []
        for p in results["policies"].values():
            s = p["summary"][m]
            cells.append("-" if s["mean"] is None else f"{s['mean']:.4g} [{s['ci95'][0]:.4g}, {s['ci95'][1]:.4g}]")
        d = results["paired_vs_reference"].get(agent, {}).get(m) if agent else None
        dcell = "-" if not d or d["mean"] is None else f"{d['mean']:+.4g} [{d['ci95'][0]:+.4g}, {d['ci95'][1]:+.4g}]"
        lines.append(f"| {m} | " + " | ".join(cells) + f" | {dcell} |")
    for label, v in (results.get("verdict_vs_reference") or {}).items():
        if results["policies"][label]["kind"] == "agent":
            lines += ["", f"**Beats {ref}: {'yes' if v['beats_reference'] else 'no'}** (criteria: "
                      "primary significantly better, guards not significantly worse; `eval.compare.CRITERIA`)."]
    (dest / "README.md").write_text("\n".join(lines) + "\n")


@dataclass
class Args:
    """Copy a finished train.train run into agents/zoo/<EnvName>/ (or write a zoo dir's README from its report)."""

    run: Annotated[str | None, tyro.conf.Positional] = None
    """run directory written by train.train"""
    model: Literal["best", "final", "best_curve"] = "best"
    """best (eval reward), final, or best_curve (lowest held-out composite of the learning curve)"""
    zoo: str = str(Path(__file__).parent / "zoo")
    """the zoo directory"""
    readme: str | None = None
    """zoo dir: write its README.md from report/ (after eval)"""
    eval_command: str = ""
    """the eval.compare command, quoted in the README"""


def ship(args: Args) -> None:
    if args.readme:
        readme = Path(args.readme)
        for name in ("report/results.json", "command.txt"):
            if not (readme / name).is_file():
                raise UsageError(f"--readme {readme}: no {name} there (ship the run and run eval.compare "
                                 f"--out {readme / 'report'} first)")
        write_readme(readme, args.eval_command)
        return
    if args.run is None:
        raise UsageError("run: give the run directory to ship (or --readme <zoo dir>)")
    run = Path(args.run)
    if not (run / "config.yaml").is_file():
        raise UsageError(f"run {run}: no config.yaml there (not a run directory of train.train)")
    if not (run / f"{args.model}.zip").is_file():
        raise UsageError(f"--model {args.model}: {run} has no {args.model}.zip (the run has not finished)")
    config = yaml.safe_load((run / "config.yaml").read_text())
    dest = output_dir(Path(args.zoo) / config["args"]["env"].split("/")[-1], "--zoo")
    shutil.copy(run / f"{args.model}.zip", dest / "model.zip")
    # what the run has replaces the zoo's; what it lacks is removed, so nothing of an earlier agent (its
    # normalization statistics above all, which load_agent would apply to this model) stays beside it
    stats = run / f"{args.model}_vecnormalize.pkl"
    for src, name in ((stats, "model_vecnormalize.pkl"),
                      *((run / n, n) for n in ("config.yaml", "command.txt", "versions.yaml", "timing.txt"))):
        if src.exists():
            shutil.copy(src, dest / name)
        elif (dest / name).exists():
            (dest / name).unlink()
    print(f"shipped {run}/{args.model}.zip -> {dest}")


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, ship, argv, description=__doc__)

if __name__ == "__main__":
    main()
