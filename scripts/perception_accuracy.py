"""Accuracy of the perception chain against ground truth, over seeded simulated frames.

    .venv/bin/python scripts/perception_accuracy.py [--frames 200] [--seed 0] [--camera kinect-v1]
                                                   [--segmenters model-free,learned] [--out DIR]

Each frame: a giver holds an object of Table I of the soft-handover seed (3 cm and larger) in one
of the three holds (pinch, multi-finger, open palm, in turn), at a random offer point, roll and
pitch; a low-precision RGB-D camera (Kinect v1 by default, the seed's camera, with its noise
model) looks at the side of the hand the palm faces (from above for the open palm) from
0.5-0.8 m, up to 25 degrees off the palm normal. MediaPipe finds the keypoints and the chain runs
once per segmenter on the same hand estimate. Against ground truth it prints:

- hand position error: to the skin surface at the true pixel between the middle and ring
  knuckles (what the seed's method measures: depth is the skin), and to the skeleton's knuckle
  midpoint (1-1.5 cm inside the hand) for reference;
- hand-plane normal error: angle to the palm normal of the hand model;
- object-point precision and recall, by pixel: an object point is right when ground-truth
  segmentation marks its pixel as the object; recall counts the object's pixels with a depth
  reading inside the 30 cm cube around the true hand;
- box centre error (to the object's true centre) and size error (sorted sides against the
  object's sorted dimensions), for objects of 3 cm and more.
Medians over the frames where the chain produced the quantity; how many did is printed too.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import handoverkit  # noqa: F401

# isort: split

import numpy as np
from tqdm import tqdm

from handoverkit.core.errors import HandoverkitError, PerceptionError, SceneError
from handoverkit.perception.box import MIN_BOX_POINTS, box_on_hand_plane
from handoverkit.perception.chain import ChainConfig, run_chain
from handoverkit.perception.hands_mediapipe import MediaPipeHands
from handoverkit.perception.object_mask import object_cloud
from handoverkit.perception.segmenter import make_segmenter
from handoverkit.sim.config import CameraMount, GiverConfig, HoldType, SceneConfig
from handoverkit.sim.scene import build_scene, look_at_quat
from handoverkit.sim.world import ENTITIES, SimWorld, instance_mask

OBJECTS_3CM = ("golf-ball", "tennis-ball", "pink-lego", "yellow-lego", "blue-lego", "banana", "lime", "orange",
               "box", "foam-brick", "soft-dice", "smarties", "marker", "green-cup", "red-cup")
HOLDS = (HoldType.PINCH, HoldType.MULTI_FINGER, HoldType.OPEN_PALM)
CUBE_HALF_M = 0.15


@dataclass
class Tally:
    values: dict[str, list[float]] = field(default_factory=dict)

    def add(self, key: str, v: float) -> None:
        self.values.setdefault(key, []).append(float(v))

    def median(self, key: str) -> str:
        v = self.values.get(key, [])
        return f"{np.median(v):7.3f} (n={len(v)})" if v else "    n/a (n=0)"


def view_side(world: SimWorld, frame) -> str:
    """'palm' when the camera looks at the palm side of the hand, 'back' when at its back (where
    curled fingers hide much of a grasped object)."""
    into_palm = world.data.xmat[world.model.body("giver/palm").id].reshape(3, 3)[:, 1]
    to_camera = np.asarray(frame.T_world_camera.position_m) - world.data.site_xpos[world.model.site("giver/palm_center").id]
    return "back" if into_palm @ to_camera > 0 else "palm"


def _world(i: int, rng: np.random.Generator, camera_model: str) -> SimWorld | None:
    hold = HOLDS[i % 3]
    obj = OBJECTS_3CM[int(rng.integers(len(OBJECTS_3CM)))]
    pos = (rng.uniform(0.45, 0.65), rng.uniform(-0.15, 0.15), rng.uniform(0.92, 1.1))
    giver = GiverConfig(hold=hold, object_position_m=pos, roll_deg=rng.uniform(-25, 25), pitch_deg=rng.uniform(-15, 15))
    probe = CameraMount(name="probe", model=camera_model, position_m=(0.5, -0.7, 1.2), look_at_m=pos)
    try:
        w = SimWorld(build_scene(SceneConfig(object=obj, giver=giver, cameras=(probe,))), seed=i)
    except SceneError:
        return None
    q = w.data.qpos[w.arm_qpos].copy()
    for _ in range(int(0.3 / w.dt)):
        w.apply_joint_servo(q)
        w.step()
    m, d = w.model, w.data
    R_palm = d.xmat[m.body("giver/palm").id].reshape(3, 3)
    normal = -R_palm[:, 1]  # out of the palm
    if hold is not HoldType.OPEN_PALM and rng.uniform() < 0.5:
        normal = -normal  # half the grasp-hold frames see the back of the hand
    target = d.site_xpos[m.site("giver/palm_center").id]
    tilt = np.radians(rng.uniform(0, 25))
    a = np.cross(normal, [0, 0, 1.0]) if abs(normal[2]) < 0.9 else np.cross(normal, [1.0, 0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(normal, a)
    az = rng.uniform(0, 2 * np.pi)
    direction = np.cos(tilt) * normal + np.sin(tilt) * (np.cos(az) * a + np.sin(az) * b)
    cam_pos = target + direction * rng.uniform(0.5, 0.8)
    cid = m.camera("cam_probe").id
    m.cam_pos[cid] = cam_pos
    m.cam_quat[cid] = look_at_quat(cam_pos, target, np.array([0.0, 0.0, 1.0]))
    import mujoco

    mujoco.mj_forward(m, d)
    return w


def _to_camera(frame, p_world: np.ndarray) -> np.ndarray:
    T = frame.T_world_camera
    return (np.atleast_2d(p_world) - np.asarray(T.position_m)) @ T.rotation


def evaluate(frame, ideal_depth, labels, world: SimWorld, result, tally: Tally, prefix: str) -> None:
    gt = world.ground_truth()
    m, d = world.model, world.data
    obj_label = ENTITIES.index("object")
    k = frame.intrinsics
    if prefix == "hand":
        if result.hand is None:
            return
        kp_cam = _to_camera(frame, gt.hand_keypoints_m)
        skeleton = 0.5 * (kp_cam[9] + kp_cam[13])
        u, v = np.round(k.project(skeleton[None])[0]).astype(int)
        est = result.hand.position_camera_m
        tally.add("hand position error vs skeleton (cm)", 100 * np.linalg.norm(est - skeleton))
        if 0 <= u < k.width_px and 0 <= v < k.height_px and labels[v, u] == ENTITIES.index("giver") and ideal_depth[v, u] > 0:
            z = ideal_depth[v, u]
            surface = np.array([(u - k.cx_px) * z / k.fx_px, (v - k.cy_px) * z / k.fy_px, z])
            tally.add("hand position error vs skin surface (cm)", 100 * np.linalg.norm(est - surface))
        R_palm = d.xmat[m.body("giver/palm").id].reshape(3, 3)
        n_gt = _to_camera(frame, R_palm[:, 1][None] + np.asarray(frame.T_world_camera.position_m))[0]
        cosang = abs(float(n_gt @ result.hand.normal_camera)) / np.linalg.norm(n_gt)
        tally.add("hand normal error (deg)", np.degrees(np.arccos(np.clip(cosang, -1, 1))))
        return
    if result.object_points is not None and len(result.object_points):
        px = np.round(k.project(result.object_points.points_m)).astype(int)
        ok = (px[:, 0] >= 0) & (px[:, 0] < k.width_px) & (px[:, 1] >= 0) & (px[:, 1] < k.height_px)
        hits = labels[px[ok, 1], px[ok, 0]] == obj_label
        tally.add(f"{prefix} object-point precision", hits.mean() if ok.any() else 0.0)
        hand_c = _to_camera(frame, 0.5 * (gt.hand_keypoints_m[9] + gt.hand_keypoints_m[13]))[0]
        vv, uu = np.nonzero((labels == obj_label) & (frame.depth_m > 0))
        z = frame.depth_m[vv, uu]
        pts = np.stack([(uu - k.cx_px) * z / k.fx_px, (vv - k.cy_px) * z / k.fy_px, z], axis=1)
        in_cube = np.all(np.abs(pts - hand_c) <= CUBE_HALF_M, axis=1)
        truth = set(zip(vv[in_cube], uu[in_cube]))
        found = set(zip(px[ok, 1], px[ok, 0]))
        if truth:
            tally.add(f"{prefix} object-point recall", len(truth & found) / len(truth))
    if result.box is not None:
        box_errors(result.box, world, frame, tally, prefix)
    if result.object_points is not None and result.hand is not None and len(result.object_points) >= MIN_BOX_POINTS:
        completed = box_on_hand_plane(result.object_points, result.hand.T_camera_hand, complete_hidden_side=True)
        box_errors(completed, world, frame, tally, f"{prefix} completed")


def box_errors(box, world: SimWorld, frame, tally: Tally, prefix: str) -> None:
    gt, obj = world.ground_truth(), world.scene.obj
    centre_world = np.array(gt.object_pose.position_m) + gt.object_pose.rotation @ np.asarray(obj.center_m)
    c = _to_camera(frame, centre_world)[0]
    tally.add(f"{prefix} box centre error (cm)", 100 * np.linalg.norm(box.center_m - c))
    size_err = np.abs(np.sort(box.extent_m) - np.sort(obj.size_m))
    tally.add(f"{prefix} box size error, median side (cm)", 100 * np.median(size_err))


def ground_truth_mask_boxes(frame, labels, world: SimWorld, hand, config: ChainConfig, tally: Tally) -> None:
    """The boxes a perfect segmenter would give (true object pixels, the noisy depth, the chain's
    hand estimate): what is left of the box error is the view's, not the segmenter's."""
    try:
        cloud = object_cloud(frame, labels == ENTITIES.index("object"), hand, cube_side_m=config.cube_side_m)
        for complete, key in ((False, "true mask"), (True, "true mask completed")):
            box_errors(box_on_hand_plane(cloud, hand.T_camera_hand, complete_hidden_side=complete), world, frame, tally, key)
    except PerceptionError:
        pass


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--camera", default="kinect-v1", help="camera model (low precision by default)")
    ap.add_argument("--segmenters", default="model-free", help="comma-separated, e.g. model-free,learned")
    ap.add_argument("--out", default="runs/perception_accuracy", help="folder for the per-frame JSON lines")
    ap.add_argument("--refine-hand", action="store_true", help="refit the hand plane without keypoints on the object mask")
    args = ap.parse_args(argv)
    try:
        config = ChainConfig(refine_hand=args.refine_hand)
        names = [s.strip() for s in args.segmenters.split(",") if s.strip()]
        masks = {n: make_segmenter(n) for n in names}
        rng = np.random.default_rng(args.seed)
        tally, detected, frames = Tally(), 0, 0
        by_hold: dict[str, Tally] = {}
        by_view: dict[str, Tally] = {}
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        log = (out / "frames.jsonl").open("w")
        hands = MediaPipeHands(max_num_hands=1)
        bar = tqdm(total=args.frames, desc="perception accuracy", unit="frame")
        i = 0
        while frames < args.frames:
            world = _world(i + args.seed * 100000, rng, args.camera)
            i += 1
            if world is None:
                continue
            frame, seg = world.render("probe", noise=True, segmentation=True)
            ideal, _ = world.render("probe", noise=False)
            labels = instance_mask(world, seg)
            frames += 1
            row = {"frame": frames - 1, "object": world.scene.config.object, "hold": world.scene.config.giver.hold.value}
            first = None
            row["view"] = view_side(world, frame)
            per_hold = by_hold.setdefault(f"{row['hold']}, {row['view']}", Tally())
            per_view = by_view.setdefault(row["view"], Tally())
            detections = hands.detect(frame.rgb)  # once per frame: every segmenter sees the same hand
            for name, segmenter in masks.items():
                res = run_chain(frame, lambda _rgb: detections, segmenter, config)  # noqa: B023  (called in this iteration)
                first = first or res
                for t in (tally, per_hold, per_view):
                    evaluate(frame, ideal.depth_m, labels, world, res, t, name)
                row[name] = res.summary()
            detected += first.detection is not None
            if first.hand is not None:
                for t in (tally, per_hold, per_view):
                    ground_truth_mask_boxes(frame, labels, world, first.hand, config, t)
            for t in (tally, per_hold, per_view):
                evaluate(frame, ideal.depth_m, labels, world, first, t, "hand")
            log.write(json.dumps(row) + "\n")
            log.flush()
            world.close()
            bar.update(1)
        bar.close()
        hands.close()
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{frames} frames, camera {args.camera}; MediaPipe found the hand in {detected} ({100 * detected / frames:.1f}%)")
    print("hand (target: position within 1.5 cm, normal within 10 deg):")
    for key in ("hand position error vs skin surface (cm)", "hand position error vs skeleton (cm)", "hand normal error (deg)"):
        print(f"  {key:48s} median {tally.median(key)}")
    print("object (targets: precision >= 0.95, recall >= 0.8, box centre within 1 cm):")
    for name in names:
        for key in ("object-point precision", "object-point recall", "box centre error (cm)", "box size error, median side (cm)",
                    "completed box centre error (cm)", "completed box size error, median side (cm)"):
            print(f"  {name:12s} {key:42s} median {tally.median(f'{name} {key}')}")
    print("boxes from the true object pixels (a perfect segmenter; the chain's hand; the same depth):")
    for key in ("box centre error (cm)", "completed box centre error (cm)"):
        print(f"  {'true mask':12s} {key:42s} median {tally.median('true mask ' + key)}")
    print("per hold and side of the hand the camera sees (median):")
    keys = ["hand position error vs skin surface (cm)", "hand normal error (deg)"] + [
        f"{n} {k}" for n in names for k in ("object-point precision", "object-point recall", "box centre error (cm)",
                                             "completed box centre error (cm)")] + [
        "true mask box centre error (cm)", "true mask completed box centre error (cm)"]
    for hold, t in sorted(by_hold.items()) + [(f"every hold, {v}", t) for v, t in sorted(by_view.items())]:
        print(f"  {hold:19s} " + "; ".join(f"{k.replace(' (cm)', '').replace(' (deg)', '')} {t.median(k).strip()}" for k in keys))
    print(f"per-frame results: {out / 'frames.jsonl'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
