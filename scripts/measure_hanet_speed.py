"""Median HANet inference time at the seed's 640x480 for the light (CPU default) and the resnet101
(seed) backbones, one frame and a five-view batch (seed 001: 31 ms a frame and 0.16 s for five
views on an RTX 2080). Prints the figures and their ratios to the seed's.

    .venv/bin/python scripts/measure_hanet_speed.py [--threads N] [--reps R] [--backbones light,resnet101]

Untrained weights (speed does not depend on them). On a shared CPU the times are upper bounds.
"""
from __future__ import annotations

import argparse
import statistics
import time

import torch

from handoverkit.learning.hanet.model import HANetConfig, build_hanet, preprocess

SEED_FRAME_S, SEED_FIVE_VIEW_S = 0.031, 0.16


def _median_s(model, batch: int, reps: int, h: int, w: int) -> float:
    rgb, depth = preprocess(torch.randint(0, 255, (batch, h, w, 3), dtype=torch.uint8), torch.rand(batch, h, w) + 0.3)
    times = []
    with torch.inference_mode():
        model(rgb, depth)  # warm-up: allocations, kernel selection
        for _ in range(reps):
            t0 = time.perf_counter()
            model(rgb, depth)
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2, help="torch threads (default 2: the VM's cores)")
    ap.add_argument("--reps", type=int, default=5, help="timed repetitions (the first, untimed, warms up)")
    ap.add_argument("--backbones", default="light,resnet101")
    ap.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480, the seed's)")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    w, h = (int(v) for v in a.size.split("x"))
    print(f"torch {torch.__version__}, {a.threads} threads, {w}x{h}, median of {a.reps}")
    for name in a.backbones.split(","):
        model = build_hanet(HANetConfig(backbone=name)).eval()
        params = sum(p.numel() for p in model.parameters()) / 1e6
        reps = a.reps if name != "resnet101" else max(2, a.reps // 2)
        one = _median_s(model, 1, reps, h, w)
        five = _median_s(model, 5, max(1, reps // 2), h, w)
        print(f"{name:10s} {params:6.1f} M params  frame {1000 * one:8.1f} ms ({one / SEED_FRAME_S:6.1f} x seed's 31 ms)"
              f"  five views {five:6.2f} s ({five / SEED_FIVE_VIEW_S:6.1f} x seed's 0.16 s)")


if __name__ == "__main__":
    main()
