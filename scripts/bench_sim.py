"""Speed of the simulated world: physics real-time factor and milliseconds per RGB-D frame.

    .venv/bin/python scripts/bench_sim.py [--scene pinch-banana] [--seconds 5] [--frames 50]

What is measured and how: `handoverkit.bench.measure.sim_speed`.
"""
from __future__ import annotations

import argparse
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.measure.sim_speed import measure_sim_speed
from handoverkit.core.errors import HandoverkitError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="pinch-banana", help="a registered scene (default pinch-banana)")
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds of physics (default 5)")
    ap.add_argument("--frames", type=int, default=50, help="frames to time (default 50)")
    args = ap.parse_args(argv)
    if args.seconds <= 0 or args.frames < 1:
        print("error: --seconds must be positive and --frames at least 1", file=sys.stderr)
        return 2
    try:
        result = measure_sim_speed(args.scene, args.seconds, args.frames)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(result.summary_lines()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
