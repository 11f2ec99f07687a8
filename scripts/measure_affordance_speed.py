"""Time the affordance segmenter on 640 x 480 frames of the robot-to-human table camera and on object crops.

    .venv/bin/python scripts/measure_affordance_speed.py --frames 30 --threads 1 [--no-mirror]

Prints the median and 90th percentile of `AffordanceSegmenter.segment` per frame and per 128 x 128
object crop (as the robot-to-human pipeline segments the objects it found; after two warm-up
calls), for the default weights unless --weights says otherwise.
"""
import argparse
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)


def main(argv=None) -> int:
    import numpy as np
    import torch

    from handoverkit.bench.measure.call_times import call_times_ms, spread_text
    from handoverkit.perception.affordance_segmenter import AffordanceSegmenter, default_weights
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.scenes import SCENES
    from handoverkit.sim.world import SimWorld

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=30)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--weights", default=str(default_weights()))
    p.add_argument("--no-mirror", action="store_true", help="segment without the mirror image")
    args = p.parse_args(argv)
    world = SimWorld(build_scene(SCENES.get("robot-to-human-hammer")), seed=0)
    frame, _ = world.render("table", noise=True)
    world.close()
    torch.set_num_threads(args.threads)
    seg = AffordanceSegmenter(args.weights, threads=args.threads, mirror=not args.no_mirror)
    rng = np.random.default_rng(0)
    h, w = frame.rgb.shape[:2]
    for what, image, depth in (("frame", frame.rgb, frame.depth_m),
                               ("object crop", frame.rgb[h // 2 - 64:h // 2 + 64, w // 2 - 64:w // 2 + 64], None)):
        # a little pixel noise per call, so no call sees the very same input twice
        ms = call_times_ms(lambda rgb, depth=depth: seg.segment(rgb, depth), lambda image=image: np.clip(
            image.astype(np.int16) + rng.integers(-3, 4, image.shape), 0, 255).astype(np.uint8), args.frames)
        print(f"affordance segment ({seg.weights.name}, {seg.config.encoder}, mirror {seg.mirror}), "
              f"{image.shape[1]} x {image.shape[0]} {what}, {args.threads} torch thread(s): {spread_text(ms)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
