"""Remake the shipped AHG-Net weights (src/handoverkit/learning/ahg/weights/ahg-small.pt and its
.pt.json sidecar: the command, the data, the training time and the validation metrics).

    .venv/bin/python scripts/train_ahg.py                    # as shipped (13 min of training plus 1-4 min of data generation)
    .venv/bin/python scripts/train_ahg.py --epochs 4 --out runs/ahg/try.pt     # any train option passes on
    .venv/bin/python scripts/train_ahg.py --full --out runs/ahg/full.pt       # the seed-sized net

Data: runs/dex_data (the simulator's grasp data, handoverkit-dex/1) when it holds >= 200 samples,
else 2000 synthetic samples, each in a random frame as a camera sees held objects
(handoverkit.learning.ahg.synthetic with rotate, written to runs/ahg_synth_rot). The orientation
head is relative to each point's approach frame (--quat-frame normal).
"""
from __future__ import annotations

import sys
from pathlib import Path

from handoverkit.learning.ahg.dataset import read_dex_manifest
from handoverkit.learning.ahg.predict import WEIGHTS_DIR
from handoverkit.learning.ahg.train import MIN_REAL_SAMPLES, main

REAL = Path("runs/dex_data")


def default_args() -> list[str]:
    try:
        real = read_dex_manifest(REAL)["count"] >= MIN_REAL_SAMPLES
    except Exception:  # absent or not (yet) in the format: fall back, as the docstring says
        real = False
    data = ["--data", str(REAL)] if real else ["--synthetic", "2000", "--synthetic-rotate", "--synthetic-dir",
                                               "runs/ahg_synth_rot"]
    out = WEIGHTS_DIR / "ahg-small.pt"
    out = out.relative_to(Path.cwd()) if out.is_relative_to(Path.cwd()) else out  # a portable command line
    return [*data, "--quat-frame", "normal", "--epochs", "30", "--time-limit-s", "780", "--out", str(out)]


if __name__ == "__main__":
    extra = sys.argv[1:]
    args = default_args()
    # later options win in argparse, so the caller's --epochs / --out / --data override the defaults
    sys.exit(main(args + extra, command="scripts/train_ahg.py"))
