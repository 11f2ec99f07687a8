"""Time per 640x480 frame of the whole perception chain on this machine.

    .venv/bin/python scripts/bench_perception.py [--frames 100] [--segmenter model-free] [--camera kinect-v1]

Frames: the giver offers objects of the soft-handover seed on an open palm (its use case) and in
pinch and multi-finger holds, seen by a 640x480 camera from 0.5-0.8 m (the accuracy script's
frames). Timed per frame, after one warm-up: keypoints (MediaPipe Hands, full model), hand pose
and plane, object mask, object points, box, and the whole chain. Prints median and 95th
percentile per stage and the ratio of the median to the 50 ms target (20 Hz closed loop).
"""
from __future__ import annotations

import argparse
import os
import platform
import sys

import handoverkit  # noqa: F401

# isort: split

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from perception_accuracy import _world  # noqa: E402  (the same seeded frames)

from handoverkit.core.errors import HandoverkitError
from handoverkit.perception.chain import run_chain
from handoverkit.perception.hands_mediapipe import MediaPipeHands
from handoverkit.perception.segmenter import make_segmenter

TARGET_MS = 50.0
STAGES = ("keypoints", "hand_pose", "object_mask", "object_points", "box", "total")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--segmenter", default="model-free")
    ap.add_argument("--camera", default="kinect-v1")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    try:
        segmenter = make_segmenter(args.segmenter)
        rng = np.random.default_rng(args.seed)
        frames, i = [], 0
        while len(frames) < args.frames:
            w = _world(i + 7919 * args.seed, rng, args.camera)
            i += 1
            if w is None:
                continue
            frames.append(w.render("probe")[0])
            w.close()
        times: dict[str, list[float]] = {s: [] for s in STAGES}
        complete, full_ms = 0, []
        with MediaPipeHands(max_num_hands=1) as hands:
            run_chain(frames[0], hands.detect, segmenter)  # warm-up
            for f in frames:
                r = run_chain(f, hands.detect, segmenter)
                complete += r.ok
                if r.ok:
                    full_ms.append(r.timings_ms["total"])
                for s in STAGES:
                    if s in r.timings_ms:
                        times[s].append(r.timings_ms[s])
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    w0 = frames[0].intrinsics
    print(f"{len(frames)} frames {w0.width_px}x{w0.height_px} ({args.camera}), segmenter {args.segmenter}; "
          f"{complete} ran to a box. {platform.machine()}, {len(os.sched_getaffinity(0))} cores, "
          f"load average {os.getloadavg()[0]:.1f} at the end")
    for s in STAGES:
        t = np.array(times[s])
        if len(t):
            print(f"  {s:14s} median {np.median(t):6.1f} ms  p95 {np.percentile(t, 95):6.1f} ms  (n={len(t)})")
    full = np.array(full_ms)
    if len(full):
        print(f"  {'total, frames that ran to a box':30s} median {np.median(full):6.1f} ms  p95 {np.percentile(full, 95):6.1f} ms  (n={len(full)})")
    med = float(np.median(full)) if len(full) else float(np.median(times["total"]))
    print(f"whole chain: median {med:.1f} ms = {med / TARGET_MS:.2f}x the {TARGET_MS:.0f} ms target "
          f"({1000 / med:.0f} Hz), over the frames that ran to a box")
    return 0


if __name__ == "__main__":
    sys.exit(main())
