"""Time per 640x480 frame of the whole perception chain on this machine.

    .venv/bin/python scripts/bench_perception.py [--frames 100] [--segmenter model-free] [--camera kinect-v1]

Frames: the giver offers objects of the soft-handover seed on an open palm (its use case) and in
pinch and multi-finger holds, seen by a 640x480 camera from 0.5-0.8 m (the accuracy script's
frames). Timed per frame, after one warm-up: keypoints (MediaPipe Hands, full model), hand pose
and plane, object mask, object points, box, and the whole chain. Prints median and 95th
percentile per stage and the ratio of the median to the 50 ms target (20 Hz closed loop).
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

TARGET_MS = 50.0
STAGES = ("keypoints", "hand_pose", "object_mask", "object_points", "box", "total")


def accuracy_frames(frames: int, seed: int = 1, camera: str = "kinect-v1") -> list[RGBDFrame]:
    """`frames` noisy frames of the accuracy measurement's seeded worlds (world i + 7919 * seed)."""
    rng = np.random.default_rng(seed)
    out: list[RGBDFrame] = []
    i = 0
    while len(out) < frames:
        w = accuracy_world(i + 7919 * seed, rng, camera)
        i += 1
        if w is None:
            continue
        out.append(w.render(CAMERA)[0])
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
        lines = [f"{self.frames} frames {self.width_px}x{self.height_px} ({self.camera}), segmenter {self.segmenter}; "
                 f"{self.complete} ran to a box. {self.machine}, {self.cores} cores, "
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
        lines.append(f"whole chain: median {med:.1f} ms = {med / TARGET_MS:.2f}x the {TARGET_MS:.0f} ms target "
                     f"({1000 / med:.0f} Hz), over the frames that ran to a box")
        return lines


def measure_perception_speed(frames: int = 100, segmenter: str = "model-free", camera: str = "kinect-v1",
                             seed: int = 1, model_complexity: int = 1) -> PerceptionSpeed:
    """Time the chain per stage on `frames` seeded frames (see the module docstring), after one warm-up.
    `model_complexity`: MediaPipe's landmark model, 1 the full one the pipelines use, 0 the lite one."""
    if frames < 1:
        raise ConfigError(f"frames must be at least 1, got {frames}")
    seg = make_segmenter(segmenter)
    images = accuracy_frames(frames, seed, camera)
    k = images[0].intrinsics
    r = PerceptionSpeed(frames=len(images), width_px=k.width_px, height_px=k.height_px, camera=camera,
                        segmenter=segmenter)
    with MediaPipeHands(max_num_hands=1, model_complexity=model_complexity) as hands:
        run_chain(images[0], hands.detect, seg)  # warm-up
        for f in images:
            res = run_chain(f, hands.detect, seg)
            r.complete += res.ok
            if res.ok:
                r.full_ms.append(res.timings_ms["total"])
            for s in STAGES:
                if s in res.timings_ms:
                    r.times_ms[s].append(res.timings_ms[s])
    r.machine, r.cores, r.load_average = platform.machine(), len(os.sched_getaffinity(0)), os.getloadavg()[0]
    return r
