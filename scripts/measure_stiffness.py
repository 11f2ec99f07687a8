"""Stiffness the impedance-controlled arm shows along each tool axis, against the command.

    .venv/bin/python scripts/measure_stiffness.py [--force 10]

For each arm: hold the tool pose under Cartesian impedance with unequal commanded stiffness
(800, 1200, 300 N/m along tool x, y, z), push the tool point with a constant force along each
axis in turn, wait for the arm to settle, and divide the force by the displacement.
"""
from __future__ import annotations

import argparse
import sys

import handoverkit  # noqa: F401
from handoverkit.bench.stiffness import measure_tool_stiffness

STIFFNESS = (800.0, 1200.0, 300.0, 60.0, 60.0, 60.0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--force", type=float, default=10.0, help="probe force in N (default 10)")
    args = ap.parse_args(argv)
    if not 0 < args.force <= 50:
        print("error: --force must be in (0, 50] N", file=sys.stderr)
        return 2
    print(f"{'arm':6s} {'axis':4s} {'commanded N/m':>14s} {'measured N/m':>13s} {'ratio':>6s}")
    for arm in ("panda", "ur5e", "iiwa7"):
        for axis, k in enumerate(measure_tool_stiffness(arm, STIFFNESS, args.force)):
            print(f"{arm:6s} {'xyz'[axis]:4s} {STIFFNESS[axis]:14.0f} {k:13.1f} {k / STIFFNESS[axis]:6.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
