"""Speed of the batch runner: N oracle episodes serially, in local processes and on Ray.

    .venv/bin/python scripts/bench_batch.py [--episodes 8] [--scene pinch-banana] [--workers 2]

What is measured and how: `handoverkit.bench.measure.batch_speed`. The ray mode needs the ray
extra (`pip install 'handoverkit[ray]'`); `--no-ray` leaves it out.
"""
from __future__ import annotations

import argparse
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.measure.batch_speed import MODES, measure_batch_speed
from handoverkit.core.errors import HandoverkitError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=8, help="episodes per mode, seeds 0..N-1 (default 8)")
    ap.add_argument("--scene", default="pinch-banana", help="a registered scene (default pinch-banana)")
    ap.add_argument("--policy", default="oracle-parallel-jaw", help="a registered policy (default oracle-parallel-jaw)")
    ap.add_argument("--workers", type=int, default=2, help="local processes and Ray workers (default 2)")
    ap.add_argument("--max-sim-s", type=float, default=25.0, help="simulated seconds per episode at most (default 25)")
    ap.add_argument("--no-ray", action="store_true", help="serial and local processes only")
    ap.add_argument("--progress", action="store_true", help="a progress bar per mode")
    args = ap.parse_args(argv)
    modes = tuple(m for m in MODES if not (args.no_ray and m == "ray"))
    try:
        result = measure_batch_speed(args.episodes, args.scene, args.policy, args.workers, args.max_sim_s, modes,
                                     progress=args.progress, on_mode=lambda m: print(f"running: {m}", file=sys.stderr))
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(result.summary_lines()))
    return 0 if result.same_outcomes else 1


if __name__ == "__main__":
    sys.exit(main())
