"""Copy a finished run into ``agents/zoo/<env-slug>/``: the model, its normalization, and how it was made.

    python -m agents.ship runs/grasp_ppo_s0 --model best

Writes ``model.zip``, ``model_vecnormalize.pkl``, ``config.yaml`` (what ``agents.policies.load_agent`` and
``eval.compare`` read), ``command.txt`` (the exact training command), ``versions.yaml`` and ``timing.txt``.
The eval report is then written into ``<zoo dir>/report`` by ``eval.compare --out``.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import yaml


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("run", help="run directory written by train.train")
    p.add_argument("--model", default="best", help="best or final")
    p.add_argument("--zoo", default=str(Path(__file__).parent / "zoo"))
    args = p.parse_args(argv)
    run = Path(args.run)
    config = yaml.safe_load((run / "config.yaml").read_text())
    dest = Path(args.zoo) / config["args"]["env"].split("/")[-1]
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy(run / f"{args.model}.zip", dest / "model.zip")
    stats = run / f"{args.model}_vecnormalize.pkl"
    if stats.exists():
        shutil.copy(stats, dest / "model_vecnormalize.pkl")
    for name in ("config.yaml", "command.txt", "versions.yaml", "timing.txt"):
        if (run / name).exists():
            shutil.copy(run / name, dest / name)
    print(f"shipped {run}/{args.model}.zip -> {dest}")


if __name__ == "__main__":
    main()
