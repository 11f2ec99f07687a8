"""Time per 640x480 frame of the whole perception chain on this machine.

    .venv/bin/python scripts/bench_perception.py [--frames 100] [--segmenter model-free] [--camera kinect-v1]
        [--model-complexity 1]   # 0: MediaPipe's lite landmark model
        [--clip-frames 10]       # frames per world at 30 Hz, MediaPipe tracking; 1: single images

What is measured and how: `handoverkit.bench.measure.perception_speed`.
"""
from __future__ import annotations

import argparse
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.measure.perception_speed import measure_perception_speed
from handoverkit.core.errors import HandoverkitError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--segmenter", default="model-free")
    ap.add_argument("--camera", default="kinect-v1")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--model-complexity", type=int, choices=(0, 1), default=1,
                    help="MediaPipe's landmark model: 1 full (the pipelines'), 0 lite")
    ap.add_argument("--clip-frames", type=int, default=10,
                    help="frames per world, 1/30 s apart, MediaPipe in tracking mode (the pipelines' stream); "
                         "1: single images")
    args = ap.parse_args(argv)
    try:
        result = measure_perception_speed(args.frames, args.segmenter, args.camera, args.seed, args.model_complexity,
                                          args.clip_frames)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(result.summary_lines()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
