"""Affordance segmenters on held-out renders, segmented as the robot-to-human pipeline does (a crop
per object, pasted back): F1 and F^w per affordance, the same protocol for every weights file.

    .venv/bin/python scripts/affordance_synthetic_compare.py runs/affordance_lite/test [--weights A.pt B.pt] [--no-mirror]
        [--depth [--focal-px F]]   # with the renders' noisy depth: parts named by their shape, as the pipeline does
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
    p.add_argument("--depth", action="store_true", help="segment with the renders' depth (parts named by shape)")
    p.add_argument("--focal-px", type=float, default=None,
                   help="the renders' focal length in pixels (default: the segmenter's, 525 px)")
    args = p.parse_args()
    data = load_dataset(args.renders, depth=args.depth)
    rgb, labels = data["rgb"], data["labels"]
    depth = data["depth_m"].astype("float32") if args.depth else None
    if args.limit:
        rgb, labels = rgb[:args.limit], labels[:args.limit]
        depth = None if depth is None else depth[:args.limit]
    for w in args.weights:
        seg = AffordanceSegmenter(w, threads=2, mirror=not args.no_mirror)
        print(json.dumps({"weights": w, **evaluate_renders(rgb, labels, seg, depth, args.focal_px), "mirror": not args.no_mirror,
                          "depth": args.depth}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
