"""Affordance segmenters on held-out renders, segmented as the robot-to-human pipeline does (a crop
per object, pasted back): F1 and F^w per affordance, the same protocol for every weights file.

    .venv/bin/python scripts/affordance_synthetic_compare.py runs/affordance_lite/test [--weights A.pt B.pt] [--no-mirror]
"""
import argparse
import json
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.learning.affordance_data import load_dataset
from handoverkit.learning.affordance_eval import evaluate_renders
from handoverkit.perception.affordance_segmenter import LITE_WEIGHTS, UNET_WEIGHTS, AffordanceSegmenter


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("renders", help="a render folder (learning.affordance_data), split 'test'")
    p.add_argument("--weights", nargs="+", default=[str(UNET_WEIGHTS), str(LITE_WEIGHTS)])
    p.add_argument("--limit", type=int, default=0, help="score only the first N views (0: all)")
    p.add_argument("--no-mirror", action="store_true", help="segment without the mirror image")
    args = p.parse_args()
    data = load_dataset(args.renders)
    rgb, labels = data["rgb"], data["labels"]
    if args.limit:
        rgb, labels = rgb[:args.limit], labels[:args.limit]
    for w in args.weights:
        print(json.dumps({"weights": w, **evaluate_renders(rgb, labels, AffordanceSegmenter(w, threads=2, mirror=not args.no_mirror)),
                          "mirror": not args.no_mirror}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
