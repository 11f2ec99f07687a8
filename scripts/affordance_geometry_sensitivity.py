"""How the affordance figures on a labelled folder move with each shape threshold of
`perception.affordance_geometry`: every threshold at half and 1.5 times its default, one at a time
(the network runs once per image; only the renaming is repeated).

    .venv/bin/python scripts/affordance_geometry_sensitivity.py DEV/umd_dev
"""
import argparse
import dataclasses
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.learning.affordance_eval import AffordanceScores, find_samples, read_depth_png, read_labels
from handoverkit.perception.affordance_geometry import PartGeometryConfig, refine_by_geometry
from handoverkit.perception.affordance_segmenter import AffordanceSegmenter
from handoverkit.sensors.image_files import read_rgb

KNOBS = ("planar_scatter_m", "flat_dish_m", "convex_rise_m", "blade_aspect")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", help="a labelled folder in UMD's layout, with *_depth.png")
    p.add_argument("--weights", help="affordance weights (default: the shipped ones)")
    args = p.parse_args()
    seg = AffordanceSegmenter(args.weights, threads=2, geometry=None)
    samples, problems = find_samples(args.folder)
    frames = []
    for s in samples:
        rgb, truth = read_rgb(s.rgb_path), read_labels(s.label_path)
        frames.append((seg.segment(rgb), truth, read_depth_png(s.depth_path, truth.shape)))
        print(f"\r{len(frames)}/{len(samples)}", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    base = PartGeometryConfig()
    configs = [("network only", None), ("defaults", base)]
    for knob in KNOBS:
        for factor in (0.5, 1.5):
            configs.append((f"{knob} x{factor:g}", dataclasses.replace(base, **{knob: getattr(base, knob) * factor})))
    names = UMD_AFFORDANCES[1:]
    print(f"{'setting':26s} {'mean':>6s} " + " ".join(f"{n[:7]:>7s}" for n in names))
    for label, cfg in configs:
        scores = AffordanceScores()
        for pred, truth, depth in frames:
            scores.add(pred if cfg is None or depth is None else refine_by_geometry(pred, depth, cfg), truth)
        r = scores.summary()
        print(f"{label:26s} {r['mean_f1']:6.3f} " + " ".join(f"{r.get('f1_' + n, float('nan')):7.3f}" for n in names))
    return 0


if __name__ == "__main__":
    sys.exit(main())
