"""Regenerate the frozen numbers of tests/test_gripper_anchors.py (``FROZEN``) from the independent model.

    python tests/anchors/make_reference.py

prints the dict to paste: per anchor case and current device, the peak contact forces (left, right) [N] and
the finger positions at the end of the run [m], from tests/anchors/brown_appendix_b.py at rtol 1e-11.
"""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from anchors.cases import CASES, DEVICES, run_independent


def main() -> None:
    print("FROZEN = {")
    for name in CASES:
        for device in DEVICES:
            r = run_independent(name, device, rtol=1e-11)
            peaks = ", ".join(f"{v:.9g}" for v in r.contact_force.max(axis=0))
            end = ", ".join(f"{v:.9e}" for v in r.finger_position[-1])
            print(f'    "{name}/{device}": dict(peaks=({peaks}), end=({end})),')
    print("}")


if __name__ == "__main__":
    main()
