"""The options of AHG-Net's training (train.py), apart from it so the command line can offer them
without importing torch."""
from __future__ import annotations

import argparse

__all__ = ["MIN_REAL_SAMPLES", "train_parser"]

MIN_REAL_SAMPLES = 200  # below this a generated folder is "too small" and synthetic data is used


def train_parser(prog: str = "python -m handoverkit.learning.ahg.train", add_help: bool = True) -> argparse.ArgumentParser:
    """Every training option; `add_help=False` to use it as a parent parser (the CLI's `train ahg-net`)."""
    ap = argparse.ArgumentParser(prog=prog, description="Train AHG-Net on handoverkit-dex/1 samples.", add_help=add_help)
    ap.add_argument("--data", help="a handoverkit-dex/1 folder (default: synthetic)")
    ap.add_argument("--data-only", action="store_true", help=f"train on --data even below {MIN_REAL_SAMPLES} samples (else synthetic)")
    ap.add_argument("--synthetic", type=int, help="train on this many synthetic samples instead")
    ap.add_argument("--synthetic-dir", help="also write the synthetic samples here (handoverkit-dex/1)")
    ap.add_argument("--synthetic-rotate", action="store_true",
                    help="each synthetic cloud in a random frame (frame camera) instead of the object frame")
    ap.add_argument("--limit", type=int, help="load at most this many samples of --data")
    ap.add_argument("--out", default="runs/ahg/ahg.pt")
    ap.add_argument("--full", action="store_true", help="the seed-sized PointNet++ (default: small, for 2 CPU cores)")
    ap.add_argument("--no-taxonomy", action="store_true", help='the "w/o taxonomy" ablation: one head set for all')
    ap.add_argument("--quat-frame", choices=("cloud", "normal"), default="cloud",
                    help="orientation head relative to the cloud's frame (the seed) or to the point's approach frame")
    ap.add_argument("--epochs", type=int, default=8)
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--val-fraction", type=float, default=0.15)
    ap.add_argument("--val-data", help="a handoverkit-dex/1 folder to validate on (other objects) instead of a "
                    "random --val-fraction of --data, whose views of one object would leak into both")
    ap.add_argument("--time-limit-s", type=float, default=840.0, help="stop training after this (default 14 min)")
    ap.add_argument("--noise-m", type=float, default=0.0,
                    help="train on points jittered by Gaussian noise of this sigma (m) per coordinate: the seed's "
                         "AHG-Net (w. noise); 0 (default): none")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    return ap
