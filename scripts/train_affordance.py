"""Generate the affordance segmenter's domain-randomised renders, train it, score it on unseen instances.

    .venv/bin/python scripts/train_affordance.py --samples 4000 --epochs 7 --threads 2 --jobs 2

writes src/handoverkit/perception/weights/affordance.pt and affordance.json
(see docs/affordance_segmentation.md).
"""
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.learning.train_affordance import main

if __name__ == "__main__":
    sys.exit(main())
