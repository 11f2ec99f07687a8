"""How often MediaPipe's bundled hand model finds the simulated giver hand.

    .venv/bin/python scripts/mediapipe_detection_rate.py [--frames 480] [--seed 0] [--out DIR [--save-frames]]

The sweep, the detection rule and the occlusion accounting: `handoverkit.bench.measure.mediapipe_rate`.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.measure.mediapipe_rate import RigBuildError, measure_detection_rate
from handoverkit.perception.hands_mediapipe import DETECTION_CONFIDENCE, PRESENCE_CONFIDENCE


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=480, help="number of poses in the sweep (default 480)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="folder for a contact sheet PNG (optional)")
    ap.add_argument("--presence", type=float, default=PRESENCE_CONFIDENCE,
                    help="MediaPipe's hand-presence threshold (min_tracking_confidence; default 0.3, the wrapper's; "
                         "MediaPipe's own is 0.5); lower it to see how far the landmark model is from accepting a frame")
    ap.add_argument("--detection", type=float, default=DETECTION_CONFIDENCE,
                    help="MediaPipe's palm-detection threshold (min_detection_confidence; default 0.3, the wrapper's; "
                         "MediaPipe's own default is 0.5)")
    ap.add_argument("--min-rate", type=float, default=None,
                    help="exit with status 1 if the detection rate over ALL frames (percent) is below this, e.g. 90")
    ap.add_argument("--min-visible-rate", type=float, default=None,
                    help="exit with status 1 if the detection rate over hand-visible frames is below this")
    ap.add_argument("--save-frames", action="store_true",
                    help="with --out: also write every frame (annotated) to DIR/frames/")
    ap.add_argument("--sheet-tiles", type=int, default=16, help="frames on the contact sheet (misses first)")
    args = ap.parse_args(argv)
    if args.frames < 1:
        ap.error("--frames must be at least 1")
    try:
        result = measure_detection_rate(args.frames, args.seed, presence=args.presence, detection=args.detection,
                                        out=args.out, save_frames=args.save_frames, sheet_tiles=args.sheet_tiles)
    except RigBuildError as exc:
        print(exc, file=sys.stderr)
        return 2
    failures = result.failures(args.min_rate, args.min_visible_rate)
    print("\n".join(result.summary_lines() + failures))
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
