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

`accuracy_world` builds these seeded frames' worlds; `perception_speed` times the chain on them.
"""
from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import SupportsFloat

import mujoco
import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from handoverkit.core.camera import RGBDFrame, points_in_camera
from handoverkit.core.errors import ConfigError, PerceptionError, SceneError
from handoverkit.core.observations import HandObservation, OrientedBox
from handoverkit.perception.box import MIN_BOX_POINTS, box_on_hand_plane
from handoverkit.perception.chain import ChainConfig, ChainResult, run_chain
from handoverkit.perception.hands_mediapipe import MediaPipeHands
from handoverkit.perception.object_mask import object_cloud
from handoverkit.perception.pointcloud import deproject_pixels
from handoverkit.perception.segmenter import make_segmenter
from handoverkit.sim.config import CameraMount, GiverConfig, HoldType, SceneConfig
from handoverkit.sim.scene import build_scene, look_at_quat
from handoverkit.sim.world import ENTITIES, SimWorld, instance_mask

OBJECTS_3CM = ("golf-ball", "tennis-ball", "pink-lego", "yellow-lego", "blue-lego", "banana", "lime", "orange",
               "box", "foam-brick", "soft-dice", "smarties", "marker", "green-cup", "red-cup")
HOLDS = (HoldType.PINCH, HoldType.MULTI_FINGER, HoldType.OPEN_PALM)
CUBE_HALF_M = 0.15
CAMERA = "probe"
HAND_KEYS = ("hand position error vs skin surface (cm)", "hand position error vs skeleton (cm)", "hand normal error (deg)")
OBJECT_KEYS = ("object-point precision", "object-point recall", "box centre error (cm)", "box size error, median side (cm)",
               "completed box centre error (cm)", "completed box size error, median side (cm)")


@dataclass
class Tally:
    """Samples per named quantity, and their medians as the report prints them."""

    values: dict[str, list[float]] = field(default_factory=dict)

    def add(self, key: str, v: SupportsFloat) -> None:
        self.values.setdefault(key, []).append(float(v))

    def median(self, key: str) -> str:
        v = self.values.get(key, [])
        return f"{np.median(v):7.3f} (n={len(v)})" if v else "    n/a (n=0)"


def view_side(world: SimWorld, frame: RGBDFrame) -> str:
    """'palm' when the camera looks at the palm side of the hand, 'back' when at its back (where
    curled fingers hide much of a grasped object)."""
    into_palm = world.data.xmat[world.model.body("giver/palm").id].reshape(3, 3)[:, 1]
    to_camera = np.asarray(frame.T_world_camera.position_m) - world.data.site_xpos[world.model.site("giver/palm_center").id]
    return "back" if into_palm @ to_camera > 0 else "palm"


def accuracy_world(i: int, rng: np.random.Generator, camera_model: str) -> SimWorld | None:
    """Frame `i`'s world (seed i, hold i mod 3), its camera 'probe' aimed at the hand; None if it cannot be built."""
    hold = HOLDS[i % 3]
    obj = OBJECTS_3CM[int(rng.integers(len(OBJECTS_3CM)))]
    pos = (rng.uniform(0.45, 0.65), rng.uniform(-0.15, 0.15), rng.uniform(0.92, 1.1))
    giver = GiverConfig(hold=hold, object_position_m=pos, roll_deg=rng.uniform(-25, 25), pitch_deg=rng.uniform(-15, 15))
    probe = CameraMount(name=CAMERA, model=camera_model, position_m=(0.5, -0.7, 1.2), look_at_m=pos)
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
    cid = m.camera(f"cam_{CAMERA}").id
    m.cam_pos[cid] = cam_pos
    m.cam_quat[cid] = look_at_quat(cam_pos, target, np.array([0.0, 0.0, 1.0]))
    mujoco.mj_forward(m, d)
    return w


def evaluate(frame: RGBDFrame, ideal_depth: NDArray[np.float32], labels: NDArray[np.int32], world: SimWorld,
             result: ChainResult, tally: Tally, prefix: str) -> None:
    """Add the errors of `result` to `tally`: the hand's with prefix 'hand', else the object's under `prefix`."""
    gt = world.ground_truth()
    m, d = world.model, world.data
    T = frame.T_world_camera
    obj_label = ENTITIES.index("object")
    k = frame.intrinsics
    if prefix == "hand":
        if result.hand is None:
            return
        kp_cam = points_in_camera(T, gt.hand_keypoints_m)
        skeleton = 0.5 * (kp_cam[9] + kp_cam[13])
        u, v = np.round(k.project(skeleton[None])[0]).astype(int)
        est = result.hand.position_camera_m
        tally.add("hand position error vs skeleton (cm)", 100 * np.linalg.norm(est - skeleton))
        if 0 <= u < k.width_px and 0 <= v < k.height_px and labels[v, u] == ENTITIES.index("giver") and ideal_depth[v, u] > 0:
            surface = deproject_pixels(u, v, ideal_depth[v, u], k)
            tally.add("hand position error vs skin surface (cm)", 100 * np.linalg.norm(est - surface))
        R_palm = d.xmat[m.body("giver/palm").id].reshape(3, 3)
        # The palm's y axis in the camera frame, as the point one unit from the camera along it.
        n_gt = points_in_camera(T, R_palm[:, 1] + np.asarray(T.position_m))[0]
        cosang = abs(float(n_gt @ result.hand.normal_camera)) / np.linalg.norm(n_gt)
        tally.add("hand normal error (deg)", np.degrees(np.arccos(np.clip(cosang, -1, 1))))
        return
    if result.object_points is not None and len(result.object_points):
        px = np.round(k.project(result.object_points.points_m)).astype(int)
        ok = (px[:, 0] >= 0) & (px[:, 0] < k.width_px) & (px[:, 1] >= 0) & (px[:, 1] < k.height_px)
        hits = labels[px[ok, 1], px[ok, 0]] == obj_label
        tally.add(f"{prefix} object-point precision", hits.mean() if ok.any() else 0.0)
        hand_c = points_in_camera(T, 0.5 * (gt.hand_keypoints_m[9] + gt.hand_keypoints_m[13]))[0]
        vv, uu = np.nonzero((labels == obj_label) & (frame.depth_m > 0))
        pts = deproject_pixels(uu, vv, frame.depth_m[vv, uu], k)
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


def box_errors(box: OrientedBox, world: SimWorld, frame: RGBDFrame, tally: Tally, prefix: str) -> None:
    """Centre error (to the object's true centre) and median side error (sorted sides) of `box`."""
    gt, obj = world.ground_truth(), world.scene.obj
    centre_world = np.array(gt.object_pose.position_m) + gt.object_pose.rotation @ np.asarray(obj.center_m)
    c = points_in_camera(frame.T_world_camera, centre_world)[0]
    tally.add(f"{prefix} box centre error (cm)", 100 * np.linalg.norm(box.center_m - c))
    size_err = np.abs(np.sort(box.extent_m) - np.sort(obj.size_m))
    tally.add(f"{prefix} box size error, median side (cm)", 100 * np.median(size_err))


def ground_truth_mask_boxes(frame: RGBDFrame, labels: NDArray[np.int32], world: SimWorld, hand: HandObservation,
                            config: ChainConfig, tally: Tally) -> None:
    """The boxes a perfect segmenter would give (true object pixels, the noisy depth, the chain's
    hand estimate): what is left of the box error is the view's, not the segmenter's."""
    try:
        cloud = object_cloud(frame, labels == ENTITIES.index("object"), hand, cube_side_m=config.cube_side_m)
        for complete, key in ((False, "true mask"), (True, "true mask completed")):
            box_errors(box_on_hand_plane(cloud, hand.T_camera_hand, complete_hidden_side=complete), world, frame, tally, key)
    except PerceptionError:
        pass


@dataclass(kw_only=True)
class PerceptionAccuracy:
    """What `measure_perception_accuracy` found; `summary_lines()` is the script's report."""

    camera: str
    segmenters: list[str]
    log_path: Path
    frames: int = 0
    detected: int = 0  # frames where MediaPipe found a hand
    tally: Tally = field(default_factory=Tally)
    by_hold: dict[str, Tally] = field(default_factory=dict)  # "hold, side" -> tally
    by_view: dict[str, Tally] = field(default_factory=dict)  # side -> tally

    def summary_lines(self) -> list[str]:
        tally, names = self.tally, self.segmenters
        lines = [f"{self.frames} frames, camera {self.camera}; MediaPipe found the hand in {self.detected} "
                 f"({100 * self.detected / self.frames:.1f}%)",
                 "hand (target: position within 1.5 cm, normal within 10 deg):"]
        lines += [f"  {key:48s} median {tally.median(key)}" for key in HAND_KEYS]
        lines.append("object (targets: precision >= 0.95, recall >= 0.8, box centre within 1 cm):")
        lines += [f"  {name:12s} {key:42s} median {tally.median(f'{name} {key}')}" for name in names for key in OBJECT_KEYS]
        lines.append("boxes from the true object pixels (a perfect segmenter; the chain's hand; the same depth):")
        lines += [f"  {'true mask':12s} {key:42s} median {tally.median('true mask ' + key)}"
                  for key in ("box centre error (cm)", "completed box centre error (cm)")]
        lines.append("per hold and side of the hand the camera sees (median):")
        keys = ["hand position error vs skin surface (cm)", "hand normal error (deg)"] + [
            f"{n} {k}" for n in names for k in ("object-point precision", "object-point recall", "box centre error (cm)",
                                                 "completed box centre error (cm)")] + [
            "true mask box centre error (cm)", "true mask completed box centre error (cm)"]
        for hold, t in sorted(self.by_hold.items()) + [(f"every hold, {v}", t) for v, t in sorted(self.by_view.items())]:
            lines.append(f"  {hold:19s} " + "; ".join(
                f"{k.replace(' (cm)', '').replace(' (deg)', '')} {t.median(k).strip()}" for k in keys))
        lines.append(f"per-frame results: {self.log_path}")
        return lines


def measure_perception_accuracy(frames: int = 200, seed: int = 0, camera: str = "kinect-v1",
                                segmenters: Sequence[str] = ("model-free",), out: Path | str = "runs/perception_accuracy",
                                refine_hand: bool = False, progress: bool = True) -> PerceptionAccuracy:
    """Run the chain on `frames` seeded frames (see the module docstring), once per segmenter; one
    JSON line per frame goes to OUT/frames.jsonl."""
    names = list(segmenters)
    if frames < 1:
        raise ConfigError(f"frames must be at least 1, got {frames}")
    if not names:
        raise ConfigError("name at least one segmenter, e.g. model-free or learned")
    config = ChainConfig(refine_hand=refine_hand)
    masks = {n: make_segmenter(n) for n in names}
    rng = np.random.default_rng(seed)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = PerceptionAccuracy(camera=camera, segmenters=names, log_path=out / "frames.jsonl")
    with r.log_path.open("w") as log, MediaPipeHands(max_num_hands=1) as hands, \
            tqdm(total=frames, desc="perception accuracy", unit="frame", disable=not progress) as bar:
        i = 0
        while r.frames < frames:
            world = accuracy_world(i + seed * 100000, rng, camera)
            i += 1
            if world is None:
                continue
            frame, seg = world.render(CAMERA, noise=True, segmentation=True)
            ideal, _ = world.render(CAMERA, noise=False)
            labels = instance_mask(world, seg)
            r.frames += 1
            giver = world.scene.config.giver
            assert giver is not None  # accuracy_world gives every scene a giver
            row: dict[str, object] = {"frame": r.frames - 1, "object": world.scene.config.object, "hold": giver.hold.value}
            first: ChainResult | None = None
            row["view"] = view_side(world, frame)
            per_hold = r.by_hold.setdefault(f"{row['hold']}, {row['view']}", Tally())
            per_view = r.by_view.setdefault(str(row["view"]), Tally())
            detections = hands.detect(frame.rgb)  # once per frame: every segmenter sees the same hand
            for name, segmenter in masks.items():
                res = run_chain(frame, lambda _rgb: detections, segmenter, config)  # noqa: B023  (called in this iteration)
                first = first or res
                for t in (r.tally, per_hold, per_view):
                    evaluate(frame, ideal.depth_m, labels, world, res, t, name)
                row[name] = res.summary()
            assert first is not None  # names is not empty
            r.detected += first.detection is not None
            if first.hand is not None:
                for t in (r.tally, per_hold, per_view):
                    ground_truth_mask_boxes(frame, labels, world, first.hand, config, t)
            for t in (r.tally, per_hold, per_view):
                evaluate(frame, ideal.depth_m, labels, world, first, t, "hand")
            log.write(json.dumps(row) + "\n")
            log.flush()
            world.close()
            bar.update(1)
    return r
