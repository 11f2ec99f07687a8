"""Compare the object segmenters (learned, model-free) on the registered handover scenes.

Scenes as registered (default appearance, no domain randomisation: not the training
distribution), every scene camera, with depth noise; MediaPipe is stood in for by the
ground-truth keypoints projected to pixels, and the hand pose is then estimated from them and
the noisy depth as the pipeline does (`estimate_hand_pose`). The score of a view is the IoU of
the segmenter's object mask with the ground-truth object pixels inside the hand's cube region.

    .venv/bin/python -m handoverkit.learning.evaluate_segmenter [--weights A.pt B.pt]

`--weights` adds a column per learned segmenter weights file (named by its file name).
"""
from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from handoverkit.core.errors import HandoverkitError
from handoverkit.perception.hand_pose import estimate_hand_pose
from handoverkit.perception.hands_mediapipe import HandDetection
from handoverkit.perception.object_mask import cube_region
from handoverkit.perception.segmenter import SEGMENTERS, make_segmenter
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import ENTITIES, SimWorld, instance_mask


def _iou(a, b) -> float:
    union = (a | b).sum()
    return float((a & b).sum() / union) if union else float("nan")


def compare_segmenters(scenes: Sequence[str] | None = None, segmenters: Sequence[str] = ("learned", "model-free"),
                       cameras: Sequence[str] = ("front", "side", "overview"), weights: Sequence[str] = ()) -> list[dict]:
    """One row per (scene, camera): the object IoU of each segmenter (NaN when the view is unusable),
    and of a learned segmenter per `weights` file (keyed by its file name)."""
    segs = {name: make_segmenter(name) for name in segmenters}
    segs.update({Path(w).name: make_segmenter("learned", weights=w) for w in weights})
    names = scenes or [n for n in SCENES.names() if SCENES.get(n).giver is not None]
    rows = []
    for scene_name in names:
        world = SimWorld(build_scene(SCENES.get(scene_name)), seed=0)
        try:
            have = {c.mount.name for c in world.scene.cameras}
            for cam in [c for c in cameras if c in have]:  # the dexterous scenes have their own two cameras
                frame, seg = world.render(cam, noise=True, segmentation=True)
                T = frame.T_world_camera.matrix
                kp = (world.ground_truth().hand_keypoints_m - T[:3, 3]) @ T[:3, :3]
                det = HandDetection(keypoints_px=frame.intrinsics.project(kp), keypoints_norm_z=np.zeros(21),
                                    handedness="Right", score=1.0)
                row: dict[str, Any] = {"scene": scene_name, "camera": cam}
                try:
                    hand = estimate_hand_pose(det, frame)
                    region = cube_region(hand, frame.intrinsics)
                except HandoverkitError as exc:
                    rows.append({**row, "error": type(exc).__name__})
                    continue
                truth = (instance_mask(world, seg) == ENTITIES.index("object")) & region.to_mask(frame.depth_m.shape)
                row["object_px"] = int(truth.sum())
                for name, s in segs.items():
                    row[name] = round(_iou(s.object_mask(frame, hand), truth), 3)
                rows.append(row)
        finally:
            world.close()
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="*", help="registered scene names (default: every human-to-robot scene)")
    p.add_argument("--segmenters", nargs="*", default=["learned", "model-free"], choices=SEGMENTERS.names())
    p.add_argument("--weights", nargs="*", default=[], help="learned segmenter weights files, a column each")
    args = p.parse_args(argv)
    try:
        rows = compare_segmenters(args.scenes, args.segmenters, weights=args.weights)
    except HandoverkitError as exc:
        print(f"error: {' '.join(str(exc).split())}")
        return 2
    columns = [*args.segmenters, *(Path(w).name for w in args.weights)]
    print(f"{'scene':28s} {'camera':9s} {'obj px':>7s} " + " ".join(f"{s[:18]:>18s}" for s in columns))
    for r in rows:
        cells = " ".join(f"{r.get(s, float('nan')):18.3f}" for s in columns)
        print(f"{r['scene']:28s} {r['camera']:9s} {r.get('object_px', 0):7d} {cells} {r.get('error', '')}")
    scored = [r for r in rows if "error" not in r and r["object_px"] > 0]
    for s in columns:
        v = np.array([r[s] for r in scored], float)
        print(f"{s}: mean object IoU {np.nanmean(v):.3f}, median {np.nanmedian(v):.3f}, IoU > 0.5 in "
              f"{int((v > 0.5).sum())}/{len(v)} views with a visible object")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
