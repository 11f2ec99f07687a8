"""Time the learned hand/object segmenter per call, as the soft pipeline calls it: `object_mask` of
a 640 x 480 front-camera frame of the pinch-banana scene (the hand's cube region cropped, the
network run at its input size, Algorithm 1), after two warm-up calls.

    .venv/bin/python scripts/measure_segmenter_speed.py --calls 30 --threads 1 [--weights A.pt B.pt]
"""
import argparse
import sys

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)


def main(argv=None) -> int:
    import numpy as np

    from handoverkit.bench.measure.call_times import call_times_ms, spread_text
    from handoverkit.perception.hand_pose import estimate_hand_pose
    from handoverkit.perception.hands_mediapipe import HandDetection
    from handoverkit.perception.segmenter import DEFAULT_WEIGHTS, LearnedSegmenter
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.scenes import SCENES
    from handoverkit.sim.world import SimWorld

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=30)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--weights", nargs="+", default=[str(DEFAULT_WEIGHTS)])
    args = p.parse_args(argv)
    world = SimWorld(build_scene(SCENES.get("pinch-banana")), seed=0)
    try:
        frame, _ = world.render("front", noise=True)
        T = frame.T_world_camera.matrix
        kp = (world.ground_truth().hand_keypoints_m - T[:3, 3]) @ T[:3, :3]
    finally:
        world.close()
    det = HandDetection(keypoints_px=frame.intrinsics.project(kp), keypoints_norm_z=np.zeros(21), handedness="Right",
                        score=1.0)
    hand = estimate_hand_pose(det, frame)
    for w in args.weights:
        seg = LearnedSegmenter(w, threads=args.threads)
        ms = call_times_ms(lambda _, seg=seg: seg.object_mask(frame, hand), lambda: None, args.calls)
        print(f"segmenter {seg.weights.name} ({seg.config.encoder}, input {seg.config.input_size_px} px), object_mask on "
              f"640 x 480, {args.threads} torch thread(s): {spread_text(ms)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
