"""Time the affordance segmenter on 640 x 480 frames of the robot-to-human table camera.

    .venv/bin/python scripts/measure_affordance_speed.py --frames 30 --threads 1

Prints the median and 90th percentile of `AffordanceSegmenter.segment` per frame (after two
warm-up frames), for the shipped weights unless --weights says otherwise.
"""
import argparse
import sys
import time

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)


def main(argv=None) -> int:
    import numpy as np
    import torch

    from handoverkit.perception.affordance_segmenter import DEFAULT_WEIGHTS, AffordanceSegmenter
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.scenes import SCENES
    from handoverkit.sim.world import SimWorld

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=30)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--weights", default=str(DEFAULT_WEIGHTS))
    args = p.parse_args(argv)
    world = SimWorld(build_scene(SCENES.get("robot-to-human-hammer")), seed=0)
    frame, _ = world.render("table", noise=True)
    world.close()
    torch.set_num_threads(args.threads)
    seg = AffordanceSegmenter(args.weights, threads=args.threads)
    rng = np.random.default_rng(0)
    times = []
    for k in range(args.frames + 2):
        # a little pixel noise per frame, so no call sees the very same input twice
        rgb = np.clip(frame.rgb.astype(np.int16) + rng.integers(-3, 4, frame.rgb.shape), 0, 255).astype(np.uint8)
        t0 = time.perf_counter()
        labels = seg.segment(rgb, frame.depth_m)
        if k >= 2:
            times.append(time.perf_counter() - t0)
    ms = 1000 * np.array(times)
    print(f"affordance segment, {frame.rgb.shape[1]} x {frame.rgb.shape[0]} frames, net input "
          f"{seg.config.input_width_px} x {seg.config.input_height_px}, {args.threads} torch thread(s): median "
          f"{np.median(ms):.1f} ms, p90 {np.percentile(ms, 90):.1f} ms over {len(ms)} frames; "
          f"labelled pixels {(labels > 0).mean():.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
