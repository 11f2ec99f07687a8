"""Planning benchmark: RRT-Connect to random reachable handover targets around a simulated human.

    .venv/bin/python scripts/bench_planning.py [--targets 200] [--arm panda] [--budget 1.0] [--seed 0]

What is measured and how: `handoverkit.bench.measure.planning_speed`.
"""
from __future__ import annotations

import argparse
import os
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.measure.planning_speed import measure_planning_speed
from handoverkit.core.errors import HandoverkitError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", type=int, default=200)
    ap.add_argument("--arm", default="panda", help="panda, ur5e or iiwa7")
    ap.add_argument("--budget", type=float, default=1.0, help="planning time budget per query (s)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if args.targets < 1:
        print("error: --targets must be at least 1", file=sys.stderr)
        return 2
    try:
        result = measure_planning_speed(args.targets, args.arm, args.budget, args.seed)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(result.summary_lines()))
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # OMPL's nanobind bindings report harmless "leaked" objects at interpreter shutdown; leaving
    # without the shutdown keeps the output readable.
    os._exit(code)
