"""Mutation run for the gripper's anchor tests: plant each 2 % change in the core, run the tests, list the kills.

    python tests/mutation/run_mutations.py [--tests tests/test_gripper_anchors.py ...] [--json out.json]
                                           [--only params.finger_mass ...]

For each mutant of tests/mutation/mutants.py the selected test files (default: the anchor tests and the
rewritten checks of tests/test_gripper_core.py) run in this process under pytest with the mutant planted. A
mutant is killed by every test that passes without a mutant and fails with it; tests that already fail
without a mutant are reported and count for nothing. All mutants share one numba compilation and the cached
runs of the independent model (it reads the true values, not the mutant's).

Prints the table (mutant, killed?, killing tests) and exits non-zero if a REQUIRED mutant survives: a 2 %
change of any mass, stiffness or feedback gain must fail at least one test.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TESTS = os.path.dirname(HERE)
ROOT = os.path.dirname(TESTS)
for path in (ROOT, TESTS):
    if path not in sys.path:
        sys.path.insert(0, path)

import pytest
from mutation.mutants import MUTANTS, planted

#: a 2 % change of each of these (every mass, stiffness and feedback gain) must be killed
REQUIRED = ("params.finger_mass", "params.armature_inertia", "ball.mass", "params.gear_stiffness", "ball.stiffness",
            "gains.a", "gains.b", "gains.c", "gains.d", "gains.e", "gains.f")

DEFAULT_TESTS = (
    os.path.join(TESTS, "test_gripper_anchors.py"),
    os.path.join(TESTS, "test_gripper_core.py") + "::test_driver_voltage_is_the_armature_circuit",
    os.path.join(TESTS, "test_gripper_core.py") + "::test_trajectory_fields_shapes_and_signs",
)


class _Outcomes:
    """pytest plugin: records the outcome of each test's call phase (and of failing set-ups)."""

    def __init__(self):
        self.passed: set[str] = set()
        self.failed: set[str] = set()

    def pytest_runtest_logreport(self, report):
        if report.when == "call" or (report.when == "setup" and report.outcome != "passed"):
            (self.passed if report.outcome == "passed" else self.failed).add(report.nodeid)


def _run_tests(tests) -> _Outcomes:
    rec = _Outcomes()
    with contextlib.redirect_stdout(io.StringIO()):  # pytest's own report: the table below says it all
        pytest.main(["-q", "-p", "no:cacheprovider", "-p", "no:xdist", "--tb=no", "--no-header", "-m", "not slow",
                     "-W", "ignore", *tests], plugins=[rec])
    return rec


def run(tests=DEFAULT_TESTS, mutants=MUTANTS, log=print) -> dict:
    """{mutant: [tests that kill it]}, plus "baseline_failures": tests failing without a mutant."""
    t0 = time.time()
    base = _run_tests(tests)
    log(f"baseline: {len(base.passed)} passed, {len(base.failed)} failed ({time.time() - t0:.0f} s)")
    for nodeid in sorted(base.failed):
        log(f"  fails without a mutant (ignored): {nodeid}")
    table = {"baseline_failures": sorted(base.failed)}
    for m in mutants:
        t1 = time.time()
        with planted(m):
            rec = _run_tests(tests)
        kills = sorted(rec.failed & base.passed)
        table[m] = kills
        short = ", ".join(k.split("::", 1)[1] for k in kills[:4]) + (f" (+{len(kills) - 4})" if len(kills) > 4 else "")
        log(f"{m:30s} {'KILLED' if kills else 'survived':8s} {len(kills):3d}  {short}  ({time.time() - t1:.0f} s)")
    return table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tests", nargs="+", default=list(DEFAULT_TESTS))
    ap.add_argument("--only", nargs="+", default=None, help="mutants to run (default: all)")
    ap.add_argument("--json", default=None, help="write the table here")
    args = ap.parse_args(argv)
    mutants = args.only or MUTANTS
    unknown = sorted(set(mutants) - set(MUTANTS))
    if unknown:
        raise SystemExit(f"unknown mutant {unknown[0]!r}; known: {', '.join(MUTANTS)}")
    table = run(args.tests, mutants)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(table, fh, indent=1)
    survivors = [m for m in REQUIRED if m in table and not table[m]]
    print("required mutants surviving:", survivors or "none")
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main())
