"""Median HANet inference time per 640x480 RGB-D frame, one frame and a five-view batch, for the
cpu (default: runs at 160x120, maps upsampled), light and resnet101 (the seed's) backbones; seed 001:
31 ms a frame and 0.16 s for five views on an RTX 2080. Prints the figures and their ratios to the seed's.

    .venv/bin/python scripts/measure_hanet_speed.py [--threads N] [--reps R] [--backbones cpu,light,resnet101] \
        [--rgb-encoders resnet,efficientnet-lite0]

What is timed is `predict.graspable_maps`: uint8 RGB and metric depth in, the four graspable
probability maps at the frame's size out (resizing to the net's input, the net under
torch.inference_mode, upsampling and the sigmoid included). Untrained weights (speed does not
depend on them). On a shared CPU the times are upper bounds; the process's CPU time a frame (median)
is printed too, which waiting for a busy core does not inflate.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from handoverkit.learning.hanet.model import HANetConfig, build_hanet
from handoverkit.learning.hanet.predict import graspable_maps

SEED_FRAME_S, SEED_FIVE_VIEW_S = 0.031, 0.16


def _times_s(model, batch: int, reps: int, h: int, w: int, clock=time.perf_counter) -> list[float]:
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (batch, h, w, 3), dtype=np.uint8)
    depth = (rng.random((batch, h, w)) + 0.3).astype(np.float32)
    graspable_maps(model, rgb, depth)  # warm-up: allocations, kernel selection
    times = []
    for _ in range(reps):
        t0 = clock()
        graspable_maps(model, rgb, depth)
        times.append(clock() - t0)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2, help="torch threads (default 2: the VM's cores)")
    ap.add_argument("--reps", type=int, default=21, help="timed repetitions (the first, untimed, warms up)")
    ap.add_argument("--backbones", default="cpu,light,resnet101")
    ap.add_argument("--rgb-encoders", default="resnet",
                    help="colour streams to time per backbone (resnet, efficientnet-lite0: the frozen ImageNet encoder)")
    ap.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480, the seed's)")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    w, h = (int(v) for v in a.size.split("x"))
    print(f"torch {torch.__version__}, {a.threads} threads, {w}x{h} frames, median of {a.reps} (fewer for the "
          "big nets)", flush=True)
    for name, encoder in ((n, e) for n in a.backbones.split(",") for e in a.rgb_encoders.split(",")):
        model = build_hanet(HANetConfig(backbone=name, rgb_encoder=encoder)).eval()
        params = sum(p.numel() for p in model.parameters()) / 1e6
        size = model.config.spec.input_size_px
        net_in = f"{size[0]}x{size[1]}" if size else f"{w}x{h}"
        reps = a.reps if name == "cpu" else max(1, min(a.reps, 5 if name == "light" else 2))
        ones = _times_s(model, 1, reps, h, w)
        cpu = statistics.median(_times_s(model, 1, reps, h, w, clock=time.process_time))
        one, five = statistics.median(ones), statistics.median(_times_s(model, 5, max(1, reps // 2), h, w))
        label = name if encoder == "resnet" else f"{name}+{encoder}"
        print(f"{label:26s} {params:6.2f} M params, net at {net_in:8s} frame {1000 * one:8.1f} ms "
              f"({one / SEED_FRAME_S:6.2f} x seed's 31 ms)  five views {1000 * five:8.1f} ms "
              f"({five / SEED_FIVE_VIEW_S:6.2f} x seed's 0.16 s); fastest frame {1000 * min(ones):.1f} ms, "
              f"CPU time a frame {1000 * cpu:.1f} ms (less sensitive to other jobs)", flush=True)


if __name__ == "__main__":
    main()
