"""How well `giver from-video` recovers an offer, on videos of the simulated giver whose true motion
is known: phase times and the hand's start offset against the truth, per scene and motion.

    .venv/bin/python scripts/measure_giver_video.py [--out runs/giver_video] [--fps 15]

Each video is rendered by bench/giver_video.py (a webcam on the robot's side, the robot hidden),
then read back exactly as `handoverkit giver from-video VIDEO --camera-pitch-deg P --hfov-deg H
--max-travel-m 0.5` reads a user's video.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.giver_video import render_offer_video, straight_offer
from handoverkit.cli.giver_cmd import read_frames
from handoverkit.core.errors import HandoverkitError
from handoverkit.perception.giver_video import GiverVideoConfig, motion_from_path, track_hand

CASES = (  # scene, camera pitch (deg), approach (m), rise (m)
    ("open-palm-tennis-ball", 35.0, 0.20, 0.06),
    ("open-palm-tennis-ball", 35.0, 0.30, 0.10),
    ("open-palm-tennis-ball", 20.0, 0.20, 0.06),
    ("pinch-banana", 20.0, 0.20, 0.06),
    ("pinch-banana", 35.0, 0.20, 0.06),
    ("multi-finger-marker", 35.0, 0.20, 0.06),
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs/giver_video"))
    ap.add_argument("--fps", type=float, default=15.0)
    args = ap.parse_args(argv)
    print("| scene | pitch | true start (fwd, up) cm | found start (fwd, up) cm | approach err s | hold err s | frames with hand |")
    print("|---|---|---|---|---|---|---|")
    for scene, pitch, reach, rise in CASES:
        truth = straight_offer(approach_m=reach, rise_m=rise, rest_s=0.6, approach_s=1.2, hold_s=1.6)
        video = args.out / f"{scene}_{pitch:.0f}_{100 * reach:.0f}cm.mp4"
        K = render_offer_video(truth, video, scene=scene, fps=args.fps, pitch_deg=pitch)
        hfov = math.degrees(2 * math.atan(K.width_px / (2 * K.fx_px)))
        config = GiverVideoConfig(camera_pitch_deg=pitch, hfov_deg=hfov, max_travel_m=0.5)
        frames, fps, _ = read_frames(video, None)
        try:
            path = track_hand(frames, fps, config)
            r = motion_from_path(path, config, source=str(video))
        except HandoverkitError as exc:
            print(f"| {scene} | {pitch:.0f} | {-100 * reach:.0f}, {-100 * rise:.0f} | failed: {exc} | | | |")
            continue
        m, start = r.motion, np.asarray(r.motion.offsets_m[0])
        # the found motion may start later than the video (its lead-in cut): compare the truth there
        t0 = r.clip_start_s
        true_start = truth.offset_m(t0)
        print(f"| {scene} | {pitch:.0f} | {100 * true_start[0]:.0f}, {100 * true_start[2]:.0f} | "
              f"{100 * start[0]:.0f}, {100 * start[2]:.0f} | {t0 + m.approach_start_s - truth.approach_start_s:+.2f} | "
              f"{t0 + m.hold_start_s - truth.hold_start_s:+.2f} | {r.frames_with_hand}/{r.frames} |")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
