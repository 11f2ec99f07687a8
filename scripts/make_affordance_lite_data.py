"""The renders the pretrained-encoder affordance segmenter trains on: close views of the tool categories
at 320 x 240, vessels labelled by face as UMD is (resumable: shards present are kept).

    .venv/bin/python scripts/make_affordance_lite_data.py [--train 6000] [--test 600] [--jobs 2]
"""
import argparse
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.learning.affordance_data import AffordanceDataConfig, generate_dataset


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--train", type=int, default=6000)
    p.add_argument("--test", type=int, default=600)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", default="runs/affordance_lite")
    p.add_argument("--categories", choices=("seed", "umd"), default="umd",
                   help="the seed's 12 categories, or those and UMD's further 7 (default)")
    args = p.parse_args()
    for split, n in (("train", args.train), ("test", args.test)):
        config = AffordanceDataConfig(samples=n, split=split, width_px=320, height_px=240, render_width_px=640,
                                      closeup_prob=0.55, table_camera_prob=0.15, distance_range_m=(0.35, 1.0),
                                      shard_size=100, umd_vessel_faces=True, categories=args.categories)
        generate_dataset(f"{args.out}/{split}", config, jobs=args.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
