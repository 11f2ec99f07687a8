"""Accuracy of the perception chain against ground truth, over seeded simulated frames.

    .venv/bin/python scripts/perception_accuracy.py [--frames 200] [--seed 0] [--camera kinect-v1]
                                                   [--segmenters model-free,learned] [--out DIR]

What is measured and how: `handoverkit.bench.measure.perception_accuracy`.
"""
from __future__ import annotations

import argparse
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.measure.perception_accuracy import measure_perception_accuracy
from handoverkit.core.errors import HandoverkitError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--camera", default="kinect-v1", help="camera model (low precision by default)")
    ap.add_argument("--segmenters", default="model-free", help="comma-separated, e.g. model-free,learned")
    ap.add_argument("--out", default="runs/perception_accuracy", help="folder for the per-frame JSON lines")
    ap.add_argument("--refine-hand", action="store_true", help="refit the hand plane without keypoints on the object mask")
    args = ap.parse_args(argv)
    names = [s.strip() for s in args.segmenters.split(",") if s.strip()]
    try:
        result = measure_perception_accuracy(args.frames, args.seed, args.camera, names, args.out, args.refine_hand)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(result.summary_lines()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
