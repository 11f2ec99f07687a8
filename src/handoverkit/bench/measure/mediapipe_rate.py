"""How often MediaPipe's bundled hand model finds the simulated giver hand.

A sweep of giver poses (the three holds, roll, pitch, frontal and lateral presentation, offer
position, two objects per hold) is rendered from a scene camera placed on the side the palm or
the back of the hand faces: the palm centre plus the palm normal (or its opposite) times a
distance of 0.5-0.9 m, tilted up to 30 degrees off the normal. A frame counts as detected when
MediaPipe returns a hand whose 21 keypoints lie, on average, within 0.2 of the diagonal of the
ground-truth keypoints' bounding box in the image.

Occlusion accounting: the camera is aimed at the palm, so in some poses the held object lies
between the camera and the fingers and no detector could see the hand. For every frame the 21
ground-truth keypoints are projected into the image and a keypoint counts as *hidden* when it
falls outside the image, or when the pixel it lands on shows a surface that is not the giver's
hand (the held object, the table, the robot; from the rendered segmentation) and that surface is
nearer the camera than the keypoint by more than OCCLUDER_MARGIN_M (1 cm; from the rendered, noise
free depth). A frame counts as *hand visible* when at most MAX_HIDDEN_FRACTION (1/3, i.e. 7 of
21) of its keypoints are hidden. The acceptance criterion asks for poses in which the palm or
the back of the hand faces the camera; a pose in which the held object covers more than a third
of the hand is not one, so the criterion's rate is the one over the hand-visible frames. The rate
over ALL frames is printed first, beside it, with the number of frames in each subset; no frame
is dropped from it.

MediaPipe runs with the wrapper's thresholds (0.3 for palm detection and hand presence; its own
defaults are 0.5, selectable with --detection 0.5 --presence 0.5).

    .venv/bin/python scripts/mediapipe_detection_rate.py [--frames 480] [--seed 0] [--out DIR [--save-frames]]

One world is built per (hold, object) and reused: the giver's mocap root, the held object and the
camera are moved, then ``mj_forward``; nothing is stepped, so the hand keeps the posture it settled
into around the object.
"""
from __future__ import annotations

import sys
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from handoverkit.core.camera import RGBDFrame, points_in_camera, project_world_points
from handoverkit.core.errors import ConfigError, HandoverkitError, SceneError
from handoverkit.core.geometry import matrix_to_quat, quat_to_matrix
from handoverkit.perception.hands_mediapipe import (
    DETECTION_CONFIDENCE,
    PRESENCE_CONFIDENCE,
    HandDetection,
    MediaPipeHands,
)
from handoverkit.sim.config import CameraMount, GiverConfig, HoldType, Presentation, SceneConfig
from handoverkit.sim.giver import hand_rotation
from handoverkit.sim.scene import build_scene, look_at_quat
from handoverkit.sim.world import ENTITIES, SimWorld, entity_ids

CAMERA = "probe"
OBJECTS_PER_HOLD = {HoldType.PINCH: ("marker", "banana"), HoldType.MULTI_FINGER: ("banana", "bottle"),
                    HoldType.OPEN_PALM: ("tennis-ball", "green-cup")}
DISTANCE_M = (0.5, 0.9)
MAX_TILT_DEG = 30.0
MATCH_FRACTION = 0.2  # of the ground-truth bounding-box diagonal
OCCLUDER_MARGIN_M = 0.01  # a non-hand surface this much nearer than a keypoint hides it
MAX_HIDDEN_FRACTION = 1 / 3  # a frame with at most this fraction of hidden keypoints shows the hand
# MediaPipe's hand skeleton, for drawing.
BONES = [(0, 1), (1, 2), (2, 3), (3, 4), (0, 5), (5, 6), (6, 7), (7, 8), (5, 9), (9, 10), (10, 11), (11, 12),
         (9, 13), (13, 14), (14, 15), (15, 16), (13, 17), (0, 17), (17, 18), (18, 19), (19, 20)]


@dataclass(frozen=True, kw_only=True)
class PoseSpec:
    index: int
    hold: HoldType
    obj: str
    side: str  # "palm" or "back": which side of the hand faces the camera
    presentation: Presentation
    roll_deg: float
    pitch_deg: float
    object_position_m: tuple[float, float, float]
    distance_m: float
    tilt_deg: float
    tilt_azimuth_rad: float
    aim_offset_m: tuple[float, float, float]


def _vec3(v: Sequence[float] | NDArray[np.float64]) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])


def sample_poses(n: int, rng: np.random.Generator) -> list[PoseSpec]:
    """The sweep's first `n` poses: holds in turn, two objects and the two sides alternating."""
    holds = list(HoldType)
    poses = []
    for i in range(n):
        hold = holds[i % 3]
        objs = OBJECTS_PER_HOLD[hold]
        while True:
            p = (rng.uniform(0.35, 0.7), rng.uniform(-0.3, 0.3), rng.uniform(0.9, 1.3))
            if 0.3 <= np.hypot(p[0], p[1]) <= 0.8:
                break
        poses.append(PoseSpec(
            index=i, hold=hold, obj=objs[(i // 3) % len(objs)], side=("palm", "back")[(i // 6) % 2],
            presentation=(Presentation.FRONTAL, Presentation.LATERAL)[int(rng.random() < 0.3)],
            roll_deg=float(rng.uniform(-60, 60)), pitch_deg=float(rng.uniform(-45, 45)),
            object_position_m=_vec3(p), distance_m=float(rng.uniform(*DISTANCE_M)),
            tilt_deg=float(np.degrees(np.arccos(rng.uniform(np.cos(np.radians(MAX_TILT_DEG)), 1.0)))),
            tilt_azimuth_rad=float(rng.uniform(0, 2 * np.pi)),
            aim_offset_m=_vec3(rng.uniform(-0.02, 0.02, 3))))
    return poses


class RigBuildError(SceneError):
    """A (hold, object) world of the sweep cannot be built."""


class PoseRig:
    """One world for a (hold, object), with the giver, the object and the camera movable."""

    def __init__(self, hold: HoldType, obj: str, seed: int) -> None:
        cam = CameraMount(name=CAMERA, model="realsense-d435", position_m=(0.55, -0.7, 1.0),
                          look_at_m=(0.55, 0.0, 1.0), width_px=640)
        self.world = SimWorld(build_scene(SceneConfig(object=obj, giver=GiverConfig(hold=hold), cameras=(cam,))), seed)
        m, d = self.world.model, self.world.data
        self.model, self.data = m, d
        self.mocap = self.world.giver_mocap
        self.cam_id = m.camera(f"cam_{CAMERA}").id
        self.obj_qadr = m.jnt_qposadr[m.joint("object_free").id]
        self.palm_center = m.site("giver/palm_center").id
        self.palm_body = m.body("giver/palm").id
        giver_bodies = {b for b in range(m.nbody) if m.body(b).name.startswith("giver/")}
        self.target_bodies = giver_bodies | {self.world.object_body}
        # The settled object, in the frame of the giver's root: kept when the hand moves.
        T_root, T_obj = self._root_T(), self._body_T(self.world.object_body)
        self.T_root_obj = np.linalg.inv(T_root) @ T_obj
        self.geomgroup = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)  # the groups the renderer shows
        self.entity_lut = entity_ids(self.world)  # geom id -> index into ENTITIES

    def _root_T(self) -> NDArray[np.float64]:
        T = np.eye(4)
        T[:3, :3] = quat_to_matrix(self.data.mocap_quat[self.mocap])
        T[:3, 3] = self.data.mocap_pos[self.mocap]
        return T

    def _body_T(self, body: int) -> NDArray[np.float64]:
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[body].reshape(3, 3)
        T[:3, 3] = self.data.xpos[body]
        return T

    def set_pose(self, spec: PoseSpec) -> bool:
        """Move the hand (with its object) and the camera; False if no unoccluded camera spot was found."""
        m, d = self.model, self.data
        cfg = GiverConfig(hold=spec.hold, presentation=spec.presentation, roll_deg=spec.roll_deg,
                          pitch_deg=spec.pitch_deg, object_position_m=spec.object_position_m)
        R_root = hand_rotation(cfg)
        # Keep the settled grip: move the root so that the object centre lands on the offer point.
        T_root = np.eye(4)
        T_root[:3, :3] = R_root
        T_root[:3, 3] = np.asarray(spec.object_position_m) - R_root @ self.T_root_obj[:3, 3]
        d.mocap_pos[self.mocap] = T_root[:3, 3]
        d.mocap_quat[self.mocap] = matrix_to_quat(R_root)
        T_obj = T_root @ self.T_root_obj
        d.qpos[self.obj_qadr:self.obj_qadr + 3] = T_obj[:3, 3]
        d.qpos[self.obj_qadr + 3:self.obj_qadr + 7] = matrix_to_quat(T_obj[:3, :3])
        mujoco.mj_forward(m, d)
        R_palm = d.xmat[self.palm_body].reshape(3, 3)
        normal = -R_palm[:, 1] if spec.side == "palm" else R_palm[:, 1]  # palm normal is -y of the palm frame
        target = d.site_xpos[self.palm_center] + np.asarray(spec.aim_offset_m)
        azimuth, distance = spec.tilt_azimuth_rad, spec.distance_m
        for attempt in range(12):
            direction = tilt_direction(normal, spec.tilt_deg if attempt == 0 else spec.tilt_deg * (1 - attempt / 12), azimuth)
            cam_pos = target + direction * distance
            if cam_pos[2] > 0.1 and self._clear_view(cam_pos, target):
                break
            azimuth += 2.4  # try another side of the cone, closer to the normal
        else:
            return False
        m.cam_pos[self.cam_id] = cam_pos
        m.cam_quat[self.cam_id] = look_at_quat(cam_pos, target, np.array([0.0, 0.0, 1.0]))
        mujoco.mj_forward(m, d)
        return True

    def _clear_view(self, cam_pos: NDArray[np.float64], target: NDArray[np.float64]) -> bool:
        """The first visible geom on the ray to the palm belongs to the hand or its object."""
        geomid = np.array([-1], dtype=np.int32)
        vec = target - cam_pos
        dist = mujoco.mj_ray(self.model, self.data, cam_pos, vec / np.linalg.norm(vec), self.geomgroup, 1, -1, geomid)
        return dist >= 0 and int(self.model.geom_bodyid[geomid[0]]) in self.target_bodies

    def close(self) -> None:
        self.world.close()


def tilt_direction(normal: NDArray[np.float64], tilt_deg: float, azimuth_rad: float) -> NDArray[np.float64]:
    """The unit direction `tilt_deg` off `normal`, at `azimuth_rad` around it."""
    n = normal / np.linalg.norm(normal)
    a = np.cross(n, [0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.cross(n, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    t = np.radians(tilt_deg)
    out: NDArray[np.float64] = np.cos(t) * n + np.sin(t) * (np.cos(azimuth_rad) * a + np.sin(azimuth_rad) * b)
    return out


def hidden_keypoints(frame: RGBDFrame, seg: NDArray[np.int32], entity_lut: NDArray[np.int_],
                     points_world: NDArray[np.float64], gt_px: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Per keypoint: True where the camera cannot see it (see the module docstring for the rule)."""
    z_kp = points_in_camera(frame.T_world_camera, points_world)[:, 2]  # optical frame: depth along +z
    h, w = seg.shape
    q = np.round(gt_px).astype(int)
    inside = (q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h) & (z_kp > 0)
    hidden = ~inside
    u, v = np.clip(q[:, 0], 0, w - 1), np.clip(q[:, 1], 0, h - 1)
    geom = seg[v, u]
    entity = np.where(geom >= 0, entity_lut[np.clip(geom, 0, None)], ENTITIES.index("background"))
    other = (entity != ENTITIES.index("giver")) & (entity != ENTITIES.index("background"))
    surface = frame.depth_m[v, u]
    hidden |= inside & other & (surface > 0) & (surface < z_kp - OCCLUDER_MARGIN_M)
    return hidden


def match(detections: list[HandDetection], gt_px: NDArray[np.float64]
          ) -> tuple[HandDetection | None, NDArray[np.float64] | None, float]:
    """The detection nearest the ground truth: (detection, per-keypoint error px, bbox diagonal px)."""
    diag = float(np.linalg.norm(gt_px.max(axis=0) - gt_px.min(axis=0)))
    best, best_err = None, None
    for det in detections:
        err = np.linalg.norm(det.keypoints_px - gt_px, axis=1)
        if best_err is None or err.mean() < best_err.mean():
            best, best_err = det, err
    return best, best_err, diag


def draw(rgb: NDArray[np.uint8], gt_px: NDArray[np.float64], det: HandDetection | None, label: str,
         ok: bool) -> NDArray[np.uint8]:
    """A BGR image of the frame with the ground-truth (green) and detected (red) skeletons and a label."""
    import cv2

    img = np.ascontiguousarray(rgb[..., ::-1])  # BGR for OpenCV drawing and writing only
    for pts, colour in ((gt_px, (0, 200, 0)), (None if det is None else det.keypoints_px, (0, 0, 255))):
        if pts is None:
            continue
        q = np.round(pts).astype(int)
        for a, b in BONES:
            cv2.line(img, tuple(q[a]), tuple(q[b]), colour, 1, cv2.LINE_AA)
        for p in q:
            cv2.circle(img, tuple(p), 3, colour, -1, cv2.LINE_AA)
    cv2.rectangle(img, (0, 0), (img.shape[1] - 1, 26), (0, 0, 0), -1)
    cv2.putText(img, label, (6, 19), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255) if ok else (80, 80, 255), 1,
                cv2.LINE_AA)
    return img


def contact_sheet(tiles: list[NDArray[np.uint8]], cols: int = 4) -> NDArray[np.uint8]:
    """The tiles at half size, `cols` to a row (the last row padded with black)."""
    import cv2

    small = [cv2.resize(t, (t.shape[1] // 2, t.shape[0] // 2), interpolation=cv2.INTER_AREA) for t in tiles]
    while len(small) % cols:
        small.append(np.zeros_like(small[0]))
    rows = [np.hstack(small[i:i + cols]) for i in range(0, len(small), cols)]
    return np.vstack(rows)


TileKey = tuple[bool, HoldType, str]  # (detected, hold, side)


def pick_tiles(tiles: dict[TileKey, list[NDArray[np.uint8]]], n: int) -> list[NDArray[np.uint8]]:
    """About half misses and half hits, taken in turn from every (hold, side)."""
    picked: list[NDArray[np.uint8]] = []
    for detected in (False, True):
        pools = [list(v) for k, v in sorted(tiles.items(), key=lambda kv: (kv[0][1].value, kv[0][2]))
                 if k[0] is detected]
        want = n - len(picked) if detected else (n + 1) // 2
        got: list[NDArray[np.uint8]] = []
        while len(got) < want and any(pools):
            for pool in pools:
                if pool and len(got) < want:
                    got.append(pool.pop(0))
        picked += got
    return picked


@dataclass(frozen=True, kw_only=True)
class FrameResult:
    """One rendered pose: whether MediaPipe found the hand, how well, and how much of it was hidden."""

    spec: PoseSpec
    detected: bool
    any: bool  # MediaPipe reported some hand
    err_rel: float | None  # mean keypoint error of the nearest detection / GT bbox diagonal
    pck02: float | None  # fraction of keypoints within 0.2 of the diagonal
    pck01: float | None
    handedness: str | None
    diag_px: float
    n_hidden: int
    visible: bool  # at most MAX_HIDDEN_FRACTION of the keypoints hidden


def rate(rows: list[FrameResult]) -> str:
    """'NN.N % (k/n)' of the detected rows."""
    if not rows:
        return "   -   (0 frames)"
    k = sum(r.detected for r in rows)
    return f"{100 * k / len(rows):5.1f} % ({k}/{len(rows)})"


def _percent_detected(rows: list[FrameResult]) -> float:
    return 100.0 * sum(r.detected for r in rows) / max(1, len(rows))


@dataclass(kw_only=True)
class DetectionRate:
    """What `measure_detection_rate` found; `summary_lines()` is the script's report."""

    seed: int
    detection: float
    presence: float
    results: list[FrameResult] = field(default_factory=list)
    skipped: list[PoseSpec] = field(default_factory=list)  # no camera spot with a clear view
    mp_times_s: list[float] = field(default_factory=list)
    render_times_s: list[float] = field(default_factory=list)
    total_s: float = 0.0
    sheet_path: Path | None = None
    sheet_frames: int = 0

    @property
    def visible(self) -> list[FrameResult]:
        return [r for r in self.results if r.visible]

    @property
    def overall_rate(self) -> float:
        """Percent of all frames detected."""
        return _percent_detected(self.results)

    @property
    def visible_rate(self) -> float:
        """Percent of the hand-visible frames detected."""
        return _percent_detected(self.visible)

    def summary_lines(self) -> list[str]:
        results, visible = self.results, self.visible
        occluded = [r for r in results if not r.visible]
        max_hidden = int(MAX_HIDDEN_FRACTION * 21)
        out = [f"MediaPipe hands (model_complexity=1, static images, detection threshold {self.detection}, presence "
               f"threshold {self.presence}) on the simulated giver hand, {len(results)} frames at 640x480 "
               f"(realsense-d435), seed {self.seed}"]
        if self.skipped:
            out.append(f"  {len(self.skipped)} poses skipped: no camera spot with a clear view of the hand")
        out += [f"a frame is detected when MediaPipe's nearest hand has mean keypoint error < {MATCH_FRACTION} x GT bbox "
                f"diagonal; a GT keypoint is hidden when it is off the image or a non-hand surface (held object, table, "
                f"robot) lies more than {100 * OCCLUDER_MARGIN_M:.0f} cm nearer the camera at its pixel; 'hand visible' "
                f"means at most {max_hidden} of 21 keypoints hidden",
                f"detection rate over ALL frames:                 {rate(results)}",
                f"detection rate over hand-visible frames:        {rate(visible)}   "
                f"[{len(visible)} of {len(results)} frames have <= {max_hidden}/21 keypoints hidden]",
                f"detection rate over hand-occluded frames:       {rate(occluded)}   "
                f"[{len(occluded)} of {len(results)} frames have > {max_hidden}/21 keypoints hidden]",
                f"  {'':19s} {'all frames':22s} hand-visible frames"]

        def line(label: str, hold: HoldType | None = None, side: str | None = None,
                 presentation: Presentation | None = None) -> None:
            def keep(r: FrameResult) -> bool:
                return ((hold is None or r.spec.hold is hold) and (side is None or r.spec.side == side)
                        and (presentation is None or r.spec.presentation is presentation))

            out.append(f"  {label:19s} {rate([r for r in results if keep(r)]):22s} {rate([r for r in visible if keep(r)])}")

        for hold in HoldType:
            line(hold.value, hold=hold)
        for side in ("palm", "back"):
            line(side + " faces", side=side)
        for hold in HoldType:
            for side in ("palm", "back"):
                line(f"  {hold.value}/{side}", hold=hold, side=side)
        for pres in Presentation:
            line(pres.value, presentation=pres)
        if results:
            hid = np.array([r.n_hidden for r in results])
            out.append(f"hidden keypoints per frame: median {np.median(hid):.0f}, frames with none hidden {np.sum(hid == 0)}, "
                       f"with 1-{max_hidden} {np.sum((hid > 0) & (hid <= max_hidden))}, with more {np.sum(hid > max_hidden)}")
        any_rate = np.mean([r.any for r in results]) if results else 0.0
        out.append(f"frames with any hand reported: {100 * any_rate:.1f} %")
        det_rows = [r for r in results if r.detected]  # these have a detection
        if det_rows:
            out.append(f"over detected frames: PCK@0.2 = {100 * np.mean([cast(float, r.pck02) for r in det_rows]):.1f} %, "
                       f"PCK@0.1 = {100 * np.mean([cast(float, r.pck01) for r in det_rows]):.1f} %, mean error = "
                       f"{np.mean([cast(float, r.err_rel) for r in det_rows]):.3f} x bbox diagonal")
            hand: dict[str, int] = defaultdict(int)
            for r in det_rows:
                hand[str(r.handedness)] += 1
            out.append("  handedness reported (unmirrored image of a right hand): "
                       + ", ".join(f"{k} {v}" for k, v in sorted(hand.items())))
        if results:
            out.append(f"GT hand bbox diagonal: median {np.median([r.diag_px for r in results]):.0f} px "
                       f"(min {min(r.diag_px for r in results):.0f}, max {max(r.diag_px for r in results):.0f})")
            out.append(f"MediaPipe time per frame: mean {1000 * np.mean(self.mp_times_s):.1f} ms, median "
                       f"{1000 * np.median(self.mp_times_s):.1f} ms; render {1000 * np.mean(self.render_times_s):.0f} "
                       f"ms/frame; total {self.total_s:.1f} s")
        misses = [r for r in results if not r.detected]
        if misses:
            out.append("missed frames: " + ", ".join(
                f"#{r.spec.index}({r.spec.hold.value[:5]}/{r.spec.side},"
                f"{'none' if r.err_rel is None else format(r.err_rel, '.2f')},hid {r.n_hidden})"
                for r in misses[:40]))
        if self.sheet_path is not None:
            out.append(f"contact sheet ({self.sheet_frames} frames, misses first; green: ground truth, red: MediaPipe): "
                       f"{self.sheet_path}")
        return out

    def failures(self, min_rate: float | None = None, min_visible_rate: float | None = None) -> list[str]:
        """A FAIL line per required rate (percent; None: not required) that was not reached."""
        lines = []
        if min_rate is not None and self.overall_rate < min_rate:
            lines.append(f"FAIL: detection rate over all frames {self.overall_rate:.1f} % is below the required "
                         f"{min_rate:.1f} %")
        if min_visible_rate is not None and self.visible_rate < min_visible_rate:
            lines.append(f"FAIL: detection rate over hand-visible frames {self.visible_rate:.1f} % is below the required "
                         f"{min_visible_rate:.1f} %")
        return lines


def measure_detection_rate(frames: int = 480, seed: int = 0, *, presence: float = PRESENCE_CONFIDENCE,
                           detection: float = DETECTION_CONFIDENCE, out: Path | None = None, save_frames: bool = False,
                           sheet_tiles: int = 16, progress: bool = True) -> DetectionRate:
    """Render the sweep's first `frames` poses (drawn with `seed`) and run MediaPipe on each.

    With `out`: a contact sheet of `sheet_tiles` frames (misses first) goes to
    OUT/mediapipe_contact_sheet_seedN.png, and with `save_frames` every annotated frame to OUT/frames/.
    Raises RigBuildError when a (hold, object) world cannot be built."""
    if frames < 1:
        raise ConfigError(f"frames must be at least 1, got {frames}")
    rng = np.random.default_rng(seed)
    poses = sample_poses(frames, rng)
    by_rig: dict[tuple[HoldType, str], list[PoseSpec]] = defaultdict(list)
    for p in poses:
        by_rig[(p.hold, p.obj)].append(p)
    r = DetectionRate(seed=seed, detection=detection, presence=presence)
    tiles: dict[TileKey, list[NDArray[np.uint8]]] = defaultdict(list)
    per_class = max(1, -(-sheet_tiles // 6))
    t0 = time.perf_counter()
    with MediaPipeHands(min_tracking_confidence=presence, min_detection_confidence=detection) as hands, \
            tqdm(total=len(poses), desc="frames", unit="frame", file=sys.stderr, disable=not progress) as bar:
        for (hold, obj), specs in by_rig.items():
            try:
                rig = PoseRig(hold, obj, seed)
            except HandoverkitError as exc:
                raise RigBuildError(f"cannot build the {hold.value} scene with {obj}: {exc}") from exc
            try:
                for spec in specs:
                    bar.update(1)
                    if not rig.set_pose(spec):
                        r.skipped.append(spec)
                        continue
                    t = time.perf_counter()
                    frame, seg = rig.world.render(CAMERA, noise=False, segmentation=True)
                    r.render_times_s.append(time.perf_counter() - t)
                    kps_world = rig.world.ground_truth().hand_keypoints_m
                    gt_px = project_world_points(frame.intrinsics, frame.T_world_camera, kps_world)
                    hidden = hidden_keypoints(frame, seg, rig.entity_lut, kps_world, gt_px)
                    n_hidden = int(hidden.sum())
                    t = time.perf_counter()
                    dets = hands.detect(frame.rgb)
                    r.mp_times_s.append(time.perf_counter() - t)
                    det, err, diag = match(dets, gt_px)
                    if det is not None and err is not None:
                        ok = bool(err.mean() < MATCH_FRACTION * diag)
                        err_rel, handedness = float(err.mean() / diag), det.handedness
                        pck02, pck01 = float(np.mean(err < 0.2 * diag)), float(np.mean(err < 0.1 * diag))
                        e = f"err {err.mean() / diag:.2f}"
                    else:
                        ok, err_rel, pck02, pck01, handedness, e = False, None, None, None, None, "no hand"
                    r.results.append(FrameResult(spec=spec, detected=ok, any=bool(dets), err_rel=err_rel, pck02=pck02,
                                                 pck01=pck01, handedness=handedness, diag_px=diag, n_hidden=n_hidden,
                                                 visible=n_hidden <= MAX_HIDDEN_FRACTION * len(hidden)))
                    if out is None:
                        continue
                    label = f"#{spec.index} {hold.value}/{obj} {spec.side} {e} hid {n_hidden}"
                    if save_frames:
                        import cv2

                        (out / "frames").mkdir(parents=True, exist_ok=True)
                        name = f"{'hit' if ok else 'miss'}_{spec.index:03d}_{hold.value}_{obj}_{spec.side}.png"
                        cv2.imwrite(str(out / "frames" / name), draw(frame.rgb, gt_px, det, label, ok))
                    pool = tiles[(ok, hold, spec.side)]
                    if len(pool) < per_class:
                        pool.append(draw(frame.rgb, gt_px, det, label, ok))
            finally:
                rig.close()
    r.total_s = time.perf_counter() - t0
    if out is not None and tiles:
        import cv2

        out.mkdir(parents=True, exist_ok=True)
        sheet = pick_tiles(tiles, sheet_tiles)
        r.sheet_path = out / f"mediapipe_contact_sheet_seed{seed}.png"
        r.sheet_frames = len(sheet)
        cv2.imwrite(str(r.sheet_path), contact_sheet(sheet))
    return r
