"""Train the affordance segmenter on the ImageNet-pretrained EfficientNet-Lite0 encoder for real images.

    .venv/bin/python scripts/make_affordance_lite_data.py           # the renders (resumable)
    .venv/bin/python scripts/train_affordance_lite.py --data runs/affordance_lite/train \
        --test runs/affordance_lite/test --epochs 6 [--resume] [--real-dir FOLDER]

writes src/handoverkit/perception/weights/affordance_lite.pt and .json (docs/real_data.md).
"""
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.learning.train_affordance_lite import main

if __name__ == "__main__":
    sys.exit(main())
