"""Write the README's benchmark tables from the benchmarks' JSON, so that a table is produced, not copied.

    python -m benchmarks.bench_gripper_envs --physics-step auto,2e-5    # out/bench_envs.json (+ .png)
    python -m benchmarks.bench_rcc                                      # out/bench_rcc.json
    python -m benchmarks.bench_gripper_core                             # out/bench_core.json
    python -m benchmarks.bench_training                                 # out/bench_training/results.json
    python -m benchmarks.readme_tables [--readme README.md] [--dry-run]

Each table sits in the README between ``<!-- readme_tables:<name> -->`` and ``<!-- /readme_tables:<name> -->``
(names: :data:`TABLES`); this replaces what is between the markers by the table rendered from that benchmark's
JSON (:func:`benchmarks.common.write_results`: the command, the machine, the load average at the start and end,
the rows), headed by one line stating the command, the machine and the load. A JSON that does not exist leaves
its table as it is (and says so); ``--dry-run`` prints the tables instead of writing the README.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from impedance_envs._cli import UsageError, run_cli

IP = "InvertedPendulum-v5"


def _int(x: float) -> str:
    """Steps per second as the README writes them: thousands separated, no decimals."""
    return f"{x:,.0f}"


def _short(x: float) -> str:
    """A mean count such as substeps: one decimal, none when whole (26.5, 50, 100)."""
    text = f"{x:.1f}"
    return text[:-2] if text.endswith(".0") else text


def caption(data: dict) -> str:
    """One line: the command, the machine and the 1-minute load average at the start and the end of the run."""
    m, load = data.get("machine", {}), data.get("load_average", {})
    where = ", ".join(str(v) for v in (m.get("cpu"), f"{m.get('cpu_count')} cores" if m.get("cpu_count") else None,
                                       m.get("platform")) if v)
    start, end = (load.get("start") or [None])[0], (load.get("end") or [None])[0]
    return (f"`{data.get('command', '?')}`: {where or 'machine not recorded'}; load average {start} at the start, "
            f"{end} at the end (1 min).")


def gripper_envs(data: dict) -> str:
    """``benchmarks.bench_gripper_envs``: per env and physics step, the single env beside InvertedPendulum-v5 and
    every batch size at every thread count."""
    rows = data["results"]
    ref = next(r["single_steps_per_s"] for r in rows if r["env"] == IP)
    envs = [r for r in rows if r["env"] != IP]
    sizes = list(dict.fromkeys(b["n_envs"] for r in envs for b in r["batched"]))
    threads = sorted({b["threads"] for r in envs for b in r["batched"]}, reverse=True)
    per = " / ".join(f"{t} thread{'s' * (t > 1)}" if i == 0 else str(t) for i, t in enumerate(threads))
    beside = all("reference_steps_per_s" in r for r in envs)  # the yardstick timed just before each env
    head = ["env", "step (mean substeps)", "single env steps/s",
            f"vs {IP} timed just before it (its steps/s)" if beside else f"vs {IP} ({_int(ref)} in the same run)"]
    head += [f"{n} batched, env-steps/s ({per})" for n in sizes]
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for r in envs:
        step = r["physics_step"]
        label = "auto" if step == "auto" else f"{float(step) * 1e6:g} us"
        ip = r["reference_steps_per_s"] if beside else ref
        ratio = f"{r['single_steps_per_s'] / ip:.2f}x" + (f" ({_int(ip)})" if beside else "")
        cells = [r["env"].split("/")[-1], f"{label} ({_short(r['mean_substeps'])})", _int(r["single_steps_per_s"]),
                 ratio]
        rate = {(b["n_envs"], b["threads"]): b["env_steps_per_s"] for b in r["batched"]}
        cells += [" / ".join(_int(rate[n, t]) if (n, t) in rate else "-" for t in threads) for n in sizes]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def rcc(data: dict) -> str:
    """``benchmarks.bench_rcc``: steps/s of each env and its ratio to InvertedPendulum-v5 (timed just before the row,
    where the JSON has it: its steps/s in brackets)."""
    beside = any("reference_steps_per_s" in r for r in data["results"])
    lines = [f"| env | steps/s | vs {IP}{' timed just before it (its steps/s)' if beside else ''} |",
             "| --- | --- | --- |"]
    for r in data["results"]:
        ip = f" ({_int(r['reference_steps_per_s'])})" if "reference_steps_per_s" in r else ""
        lines.append(f"| {r['env'].removeprefix('impedance_envs/')} | {_int(r['steps_per_s'])} | "
                     f"{r['vs_inverted_pendulum']:.2f}x{ip} |")
    return "\n".join(lines)


def gripper_core(data: dict) -> str:
    """``benchmarks.bench_gripper_core``: each compiled RK4 run, with LSODA at matched accuracy: plain scipy (the
    interpreted functions) and on the compiled functions."""
    rows = data["results"]
    lines = ["| Fig. 5 closure, 0.25 s | wall | simulated s / wall s | peak-force error | "
             "vs plain scipy LSODA at matched accuracy | vs LSODA on the compiled functions, matched |",
             "| --- | --- | --- | --- | --- | --- |"]

    def matched(r: dict, prefix: str, solver: str) -> str:
        if f"{prefix}_matched" not in r:
            return "-"
        rtol = r[f"{prefix}_matched_rtol"]
        ref = next(s for s in rows if s["case"] == r["case"] and s["solver"] == f"{solver}, rtol {rtol}")
        return f"{r[f'{prefix}_matched']:.0f}x (rtol {rtol}: {ref['wall_s']:.2g} s)"

    for r in rows:
        if not r["solver"].startswith("compiled RK4"):
            continue
        case = re.search(r"\((.*)\)", r["case"])
        label = f"{case.group(1) if case else r['case']}, RK4 {r['solver'].split('h = ')[-1]}"
        label += " (default)" if r.get("default_step") else ""
        lines.append(f"| {label} | {r['wall_s'] * 1e3:.1f} ms | {r['sim_per_wall']:.0f} | "
                     f"{r['peak_error'] * 100:.2g} % | {matched(r, 'vs_scipy', 'plain scipy LSODA')} | "
                     f"{matched(r, 'vs_compiled_lsoda', 'LSODA on the compiled functions')} |")
    return "\n".join(lines)


#: The profile categories of ``benchmarks.bench_training`` in the order of the table, with their names there.
PROFILE = {"env": "env", "policy": "policy", "buffer": "buffer", "update": "update", "other": "rest"}


def _algo_label(rows: list[dict]) -> str:
    r = max(rows, key=lambda r: r["n_envs"])
    hp = r["hyperparams"]
    if r["algo"] == "ppo":
        return (f"PPO (rollout {r['n_envs'] * hp['n_steps']}, minibatch {hp['batch_size']}, "
                f"{hp['n_epochs']} epoch{'s' * (hp['n_epochs'] != 1)})")
    g = hp.get("gradient_steps", 1)
    return f"{r['algo'].upper()} (batch {hp['batch_size']}, {g} gradient step{'s' * (g != 1)} per vector step)"


def training(data: dict) -> str:
    """``benchmarks.bench_training``: training env-steps/s per algo over n_envs and torch threads, and where the
    time goes at the largest n_envs with the most threads."""
    rows = data["results"]
    algos = list(dict.fromkeys(r["algo"] for r in rows))
    sizes = sorted({r["n_envs"] for r in rows})
    threads = sorted({r["torch_threads"] for r in rows})
    head = ["algo"] + [f"n_envs {' / '.join(map(str, sizes))}, torch threads {t} [env-steps/s]" if i == 0
                       else f"same, {t} threads" for i, t in enumerate(threads)]
    head.append(f"where the time goes at {sizes[-1]} envs ({threads[-1]} thread{'s' * (threads[-1] > 1)})")
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for algo in algos:
        mine = [r for r in rows if r["algo"] == algo]
        rate = {(r["n_envs"], r["torch_threads"]): r["env_steps_per_s"] for r in mine}
        cells = [_algo_label(mine)]
        cells += [" / ".join(_int(rate[n, t]) if (n, t) in rate else "-" for n in sizes) for t in threads]
        top = next((r for r in mine if r["n_envs"] == sizes[-1] and r["torch_threads"] == threads[-1]), None)
        if top is None:
            cells.append("-")
        else:
            parts = top["profile_s"]
            order = [k for k in PROFILE if k in parts] + [k for k in parts if k not in PROFILE]
            cells.append(", ".join(f"{PROFILE.get(k, k)} {100 * parts[k] / top['wall_s']:.0f} %" for k in order))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: name in the README markers -> (default JSON path, renderer).
TABLES: dict[str, tuple[str, Callable[[dict], str]]] = {
    "gripper_envs": ("out/bench_envs.json", gripper_envs),
    "rcc": ("out/bench_rcc.json", rcc),
    "gripper_core": ("out/bench_core.json", gripper_core),
    "training": ("out/bench_training/results.json", training),
}


def render(name: str, data: dict) -> str:
    """The block that goes between the markers of ``name``: the caption line, a blank line and the table."""
    return caption(data) + "\n\n" + TABLES[name][1](data)


def replace_block(text: str, name: str, block: str) -> str:
    """``text`` with what is between the markers of ``name`` replaced by ``block``, indented as the start marker
    (a table inside a list item stays in it); a README without the markers is a ValueError naming them."""
    start, end = f"<!-- readme_tables:{name} -->", f"<!-- /readme_tables:{name} -->"
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"no {start} ... {end} block")
    indent = text[text.rfind("\n", 0, i) + 1:i]
    body = "\n".join(indent + line if line else line for line in block.split("\n"))
    return text[:i + len(start)] + "\n" + body + "\n" + indent + text[j:]


@dataclass
class Args:
    """Write the README's benchmark tables from the benchmarks' JSON."""

    readme: Path = Path("README.md")
    """the README with the readme_tables markers"""
    envs: Path = Path(TABLES["gripper_envs"][0])
    """JSON of benchmarks.bench_gripper_envs"""
    rcc: Path = Path(TABLES["rcc"][0])
    """JSON of benchmarks.bench_rcc"""
    core: Path = Path(TABLES["gripper_core"][0])
    """JSON of benchmarks.bench_gripper_core"""
    training: Path = Path(TABLES["training"][0])
    """JSON of benchmarks.bench_training"""
    dry_run: bool = False
    """print the tables, do not write the README"""


def run(args: Args) -> None:
    if not args.readme.is_file():
        raise UsageError(f"--readme {args.readme}: no such file")
    text = args.readme.read_text()
    for name, path, flag in (("gripper_envs", args.envs, "--envs"), ("rcc", args.rcc, "--rcc"),
                             ("gripper_core", args.core, "--core"), ("training", args.training, "--training")):
        if not path.is_file():
            print(f"{name}: {path} not found, table left as it is")
            continue
        try:
            block = render(name, json.loads(path.read_text()))
        except (json.JSONDecodeError, KeyError, TypeError, StopIteration) as exc:
            raise UsageError(f"{flag} {path}: not the JSON of its benchmark ({type(exc).__name__}: {exc})") from None
        if args.dry_run:
            print(f"<!-- readme_tables:{name} -->\n{block}\n")
            continue
        try:
            text = replace_block(text, name, block)
        except ValueError as exc:
            raise UsageError(f"--readme {args.readme}: {exc}") from None
        print(f"{name}: table rendered from {path}")
    if not args.dry_run:
        args.readme.write_text(text)


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, run, argv, description=__doc__)


if __name__ == "__main__":
    main()
