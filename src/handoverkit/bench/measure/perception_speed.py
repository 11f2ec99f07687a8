"""Time per 640x480 frame of the whole perception chain on this machine.

    .venv/bin/python scripts/bench_perception.py [--frames 100] [--segmenter model-free] [--camera kinect-v1]
        [--clip-frames 10]   # 1: single images

Frames: the giver offers objects of the soft-handover seed on an open palm (its use case) and in
pinch and multi-finger holds, seen by a 640x480 camera from 0.5-0.8 m (the accuracy script's
worlds). Each world gives a clip of `clip_frames` frames 1/30 s apart, as a 30 Hz camera would
(the giver holding still, a new depth and colour noise per frame), and MediaPipe runs in its
tracking mode over the clip, as the soft pipeline runs it: one frame before the clip, untimed,
acquires the hand, whose cost the single-image figures give (`clip_frames=1`: every frame is
its own world and MediaPipe runs in single-image mode). Timed per frame: keypoints (MediaPipe
Hands), hand pose and plane, object mask, object points, box, and the whole chain. Prints median
and 95th percentile per stage and the ratio of the median to a 30 Hz camera's 33 ms.
"""
from __future__ import annotations

import os
import platform
from dataclasses import dataclass, field

import numpy as np

from handoverkit.bench.measure.perception_accuracy import CAMERA, accuracy_world
from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import ConfigError
from handoverkit.perception.chain import run_chain
from handoverkit.perception.hands_mediapipe import MediaPipeHands
from handoverkit.perception.segmenter import make_segmenter

TARGET_MS = 1000.0 / 30  # a 30 Hz camera's frame period
STAGES = ("keypoints", "hand_pose", "object_mask", "object_points", "box", "total")


def accuracy_frames(frames: int, seed: int = 1, camera: str = "kinect-v1") -> list[RGBDFrame]:
    """`frames` noisy frames of the accuracy measurement's seeded worlds (world i + 7919 * seed)."""
    return [clip[0] for clip in accuracy_clips(frames, 1, seed, camera)]


def accuracy_clips(clips: int, clip_frames: int, seed: int = 1, camera: str = "kinect-v1") -> list[list[RGBDFrame]]:
    """`clips` clips of `clip_frames` noisy frames 1/30 s apart, one per seeded world (world i +
    7919 * seed); the arm is servoed still between frames."""
    rng = np.random.default_rng(seed)
    out: list[list[RGBDFrame]] = []
    i = 0
    while len(out) < clips:
        w = accuracy_world(i + 7919 * seed, rng, camera)
        i += 1
        if w is None:
            continue
        q = w.data.qpos[w.arm_qpos].copy()
        clip = []
        for k in range(clip_frames):
            if k:
                for _ in range(max(1, round(1 / 30 / w.dt))):
                    w.apply_joint_servo(q)
                    w.step()
            clip.append(w.render(CAMERA)[0])
        out.append(clip)
        w.close()
    return out


@dataclass(kw_only=True)
class PerceptionSpeed:
    """What `measure_perception_speed` found; `summary_lines()` is the script's report."""

    frames: int
    width_px: int
    height_px: int
    camera: str
    segmenter: str
    clip_frames: int = 1  # frames per world; over 1: MediaPipe's tracking mode across each clip
    complete: int = 0  # frames that ran to a box
    times_ms: dict[str, list[float]] = field(default_factory=lambda: {s: [] for s in STAGES})
    full_ms: list[float] = field(default_factory=list)  # whole chain, frames that ran to a box
    machine: str = ""
    cores: int = 0
    load_average: float = 0.0  # 1-minute load average at the end of the measurement

    @property
    def median_ms(self) -> float:
        """The chain's median time over the frames that ran to a box (over all frames if none did)."""
        full = np.array(self.full_ms)
        return float(np.median(full)) if len(full) else float(np.median(self.times_ms["total"]))

    def summary_lines(self) -> list[str]:
        mode = ("single images" if self.clip_frames == 1
                else f"clips of {self.clip_frames} frames at 30 Hz, MediaPipe tracking")
        lines = [f"{self.frames} frames {self.width_px}x{self.height_px} ({self.camera}, {mode}), segmenter "
                 f"{self.segmenter}; {self.complete} ran to a box. {self.machine}, {self.cores} cores, "
                 f"load average {self.load_average:.1f} at the end"]
        for s in STAGES:
            t = np.array(self.times_ms[s])
            if len(t):
                lines.append(f"  {s:14s} median {np.median(t):6.1f} ms  p95 {np.percentile(t, 95):6.1f} ms  (n={len(t)})")
        full = np.array(self.full_ms)
        if len(full):
            lines.append(f"  {'total, frames that ran to a box':30s} median {np.median(full):6.1f} ms  "
                         f"p95 {np.percentile(full, 95):6.1f} ms  (n={len(full)})")
        med = self.median_ms
        lines.append(f"whole chain: median {med:.1f} ms = {med / TARGET_MS:.2f}x a 30 Hz camera's {TARGET_MS:.1f} ms "
                     f"({1000 / med:.0f} Hz), over the frames that ran to a box")
        return lines


def measure_perception_speed(frames: int = 100, segmenter: str = "model-free", camera: str = "kinect-v1",
                             seed: int = 1, model_complexity: int = 1, clip_frames: int = 10) -> PerceptionSpeed:
    """Time the chain per stage on `frames` seeded frames (see the module docstring), after one warm-up.
    `model_complexity`: MediaPipe's landmark model, 1 the full one the pipelines use, 0 the lite one.
    `clip_frames`: frames per world, 1 for single images."""
    if frames < 1:
        raise ConfigError(f"frames must be at least 1, got {frames}")
    if not 1 <= clip_frames <= 300:
        raise ConfigError(f"clip_frames must be in [1, 300], got {clip_frames}")
    seg = make_segmenter(segmenter)
    stream = clip_frames > 1
    # a stream's clip starts with one untimed frame that acquires the hand
    clips = accuracy_clips(-(-frames // clip_frames), clip_frames + stream, seed, camera)
    k = clips[0][0].intrinsics
    r = PerceptionSpeed(frames=0, width_px=k.width_px, height_px=k.height_px, camera=camera,
                        segmenter=segmenter, clip_frames=clip_frames)
    with MediaPipeHands(max_num_hands=1, model_complexity=model_complexity) as hands:
        run_chain(clips[0][0], hands.detect, seg)  # warm-up
        for clip in clips:
            tracker = (MediaPipeHands(max_num_hands=1, model_complexity=model_complexity, static_image_mode=False)
                       if stream else None)
            detect = tracker.detect if tracker is not None else hands.detect
            if stream:
                run_chain(clip[0], detect, seg)
            for f in clip[int(stream):][:frames - r.frames]:
                res = run_chain(f, detect, seg)
                r.frames += 1
                r.complete += res.ok
                if res.ok:
                    r.full_ms.append(res.timings_ms["total"])
                for s in STAGES:
                    if s in res.timings_ms:
                        r.times_ms[s].append(res.timings_ms[s])
            if tracker is not None:
                tracker.close()
    r.machine, r.cores, r.load_average = platform.machine(), len(os.sched_getaffinity(0)), os.getloadavg()[0]
    return r
