"""Markdown tables for a zoo README from one ``eval.compare`` report holding several training seeds' agents.

    python -m agents.seed_report agents/zoo/RccContact-v0/report/results.json

Per policy: the composite score, success and the env's criteria metrics (mean [95 % interval]); the headroom
captured on the composite and each criteria metric against ``analog`` and ``oracle``,
(analog - policy) / (analog - oracle) on the means; for every policy but the reference, the paired differences
against the report's reference (``--reference`` of eval.compare) and the verdict of ``eval.compare.CRITERIA``;
and the mean over the agents (the seeds) of each per-seed number. ``--seeds LABEL ...`` names the policies
that are seeds (by default every agent of the report): a start point or an earlier model evaluated beside the
seeds is then reported in its row without entering their mean.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
import tyro

from impedance_envs._cli import UsageError, run_cli


def _cell(s: dict) -> str:
    if s.get("mean") is None:
        return "-"
    return f"{s['mean']:.4g} [{s['ci95'][0]:.4g}, {s['ci95'][1]:.4g}]"


def _headroom(pols: dict, label: str, metric: str) -> float | None:
    from eval.compare import headroom_value

    if "analog" not in pols or "oracle" not in pols:
        return None
    return headroom_value(*(pols[x]["summary"].get(metric, {}).get("mean") for x in ("analog", "oracle", label)))


def _composite_intervals(results: dict) -> dict:
    """Each policy's composite headroom interval (``eval.compare.headroom_intervals``) where the report holds the
    episodes' rows, else nothing."""
    from eval.compare import headroom_intervals

    if not all("rows" in p for p in results["policies"].values()):
        return {}
    return {label: row["composite"] for label, row in headroom_intervals(results).items() if "composite" in row}


def report(results: dict, seeds: list[str] | None = None) -> str:
    """The tables (module docstring); ``seeds``: the labels averaged in the mean row (None: every agent)."""
    from eval.compare import CRITERIA

    pols, ref = results["policies"], results["reference"]
    crit = CRITERIA.get(results["env"], {})
    checks = [(m if m in results["metric_names"] else m.replace("_capped", ""), role)
              for role in ("primary", "guards") for m, _ in crit.get(role, [])]
    metrics = ["composite", "success"] + [m for m, _ in checks]
    agents = [k for k, v in pols.items() if v["kind"] == "agent"]
    if seeds is not None:
        unknown = [x for x in seeds if x not in agents]
        if unknown or not seeds:
            raise ValueError(f"seeds: {unknown or seeds!r} not among the report's agents {agents}")
        agents = list(seeds)
    ci = _composite_intervals(results)
    lines = [f"{results['n_episodes']} episodes ({results['objects_source']}); mean [95 % interval]; headroom = "
             "(analog - policy) / (analog - oracle) on the means" + (" (the composite's with its 95 % paired bootstrap "
             "interval over the objects, eval.compare.headroom_intervals)" if ci else "") + ":", "",
             "| policy | " + " | ".join(metrics) + " | headroom: " + " / ".join(["composite"] + [m for m, _ in checks])
             + " |", "|---|" + "---|" * (len(metrics) + 1)]
    for label, p in pols.items():
        hr = [_headroom(pols, label, m) for m in ["composite"] + [m for m, _ in checks]]
        cells = ["-" if h is None else f"{h:.2f}" for h in hr]
        if hr[0] is not None and label in ci and None not in ci[label]:
            cells[0] += f" [{ci[label][0]:.2f}, {ci[label][1]:.2f}]"
        lines.append(f"| {label} | " + " | ".join(_cell(p["summary"][m]) for m in metrics) + " | " + " / ".join(cells)
                     + " |")
    if agents:
        means = [np.mean([pols[a]["summary"][m]["mean"] for a in agents]) for m in metrics]
        hr = [np.mean([_headroom(pols, a, m) for a in agents]) if "oracle" in pols else None
              for m in ["composite"] + [m for m, _ in checks]]
        lines.append(f"| **mean of the {len(agents)} seeds** | " + " | ".join(f"{v:.4g}" for v in means) + " | "
                     + " / ".join("-" if h is None else f"{h:.2f}" for h in hr) + " |")
    lines += ["", f"Paired differences against `{ref}` on the same objects (policy - {ref}, 95 % interval) and the "
              "verdict of `eval.compare.CRITERIA` (primary significantly better, no guard significantly worse):", "",
              "| policy | " + " | ".join(f"{m} ({role})" for m, role in checks) + " | composite | beats "
              f"{ref} |", "|---|" + "---|" * (len(checks) + 2)]
    for label, diffs in results["paired_vs_reference"].items():
        v = (results.get("verdict_vs_reference") or {}).get(label, {})
        cells = []
        for m, _ in checks + [("composite", "")]:
            d = diffs.get(m, {})
            cells.append("-" if d.get("mean") is None else
                         f"{d['mean']:+.4g} [{d['ci95'][0]:+.4g}, {d['ci95'][1]:+.4g}]")
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {'yes' if v.get('beats_reference') else 'no'} |")
    return "\n".join(lines) + "\n"


@dataclass
class Args:
    """Per-seed and mean tables of the agents in one eval.compare report."""

    results: Annotated[str, tyro.conf.Positional]
    """results.json written by eval.compare"""
    seeds: list[str] | None = None
    """labels of the agents averaged in the mean row (default: every agent of the report)"""


def run(a: Args) -> None:
    path = Path(a.results)
    if not path.is_file():
        raise UsageError(f"results {path}: no such file")
    try:
        text = report(json.loads(path.read_text()), a.seeds)
    except ValueError as e:
        raise UsageError(str(e)) from None
    print(text, end="")


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, run, argv, description=__doc__)


if __name__ == "__main__":
    main()
