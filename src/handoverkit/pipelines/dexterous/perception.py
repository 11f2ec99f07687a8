"""The dexterous seed's perception (002, Sec. V-A, V-B, Fig. 4, 5, 7) on two rendered frames, stage by
stage with wall times (its Table III: input, points, filter):

  input    one frame of each camera: the low-precision one (RGB + depth) and the high-precision one
           (its depth as the scene cloud)
  points   the low camera's image cropped to half its width around where offers are made (the
           seed crops "the half image" by its camera mounting; without a hand there, the left and
           then the right half are tried, for a giver in another position); MediaPipe's hands in that half and
           the object mask of the project's segmenter give the hand and object boxes (the seed's
           100DOH hand-object detector cannot be had here), the hand box nearest the object box is
           the giver's (the idle hand is dropped by that distance, as in the seed's Fig. 6); YCbCr
           skin inside the boxes splits hand pixels from object pixels; both deprojected through
           the low camera's depth: the coarse hand and object points
  filter   the high camera's cloud cropped to a 50 cm cube around the giver's hand (the seed's
           cube is fixed in its workspace; the hand is where the handover is); ICP refines
           the low camera's cloud in that cube onto it and the correction moves the coarse points;
           the scene points within 3 cm of the coarse object points and farther than 3 cm from the
           coarse hand points (both FPS-reduced to 256) are the precise object points

Nothing here reads the simulator; a stage that cannot produce its output raises PerceptionError
with the reason (the pipeline then waits for the next frame). `DexPerception` keeps what lives
across one episode's frames: the hand searches per region of interest, the segmenter, the times.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import HandoverkitError, PerceptionError
from handoverkit.core.observations import PointCloud
from handoverkit.perception.hand_detectors import HandDetectors
from handoverkit.perception.hand_pose import estimate_hand_pose
from handoverkit.perception.hand_search import HandSearch, from_crop
from handoverkit.perception.handover_points import Box2D, coarse_points, giving_hand, object_box
from handoverkit.perception.pointcloud import cloud_from_frame, extract_object_points, icp
from handoverkit.perception.segmenter import make_segmenter
from handoverkit.pipelines.dexterous.config import MODULES, DexPerceptionSettings, DexterousAhgConfig

ICP_POINTS = 4000


@dataclass(frozen=True, kw_only=True)
class DexObservation:
    """What one pair of frames gave, world frame."""

    hand_points_m: NDArray[np.float64]  # the giver's hand (coarse, ICP-corrected)
    coarse_object_m: NDArray[np.float64]
    object_points_m: NDArray[np.float64]  # precise, from the high camera
    high_camera_m: NDArray[np.float64]  # the high camera's origin, to turn normals towards it
    hand_box: Box2D
    object_box: Box2D
    roi_u: tuple[int, int]
    icp_fitness: float | None
    timings_s: dict[str, float]


def roi_columns(frame: RGBDFrame, look_at_m: NDArray[np.float64], fraction: float) -> tuple[int, int]:
    """[u0, u1): `fraction` of the image width, centred on the projection of `look_at_m` and kept
    inside the image."""
    w = frame.intrinsics.width_px
    keep = max(1, int(round(fraction * w)))
    p = frame.T_world_camera.inverse().transform_points(np.asarray(look_at_m, float)[None])[0]
    u = frame.intrinsics.cx_px + frame.intrinsics.fx_px * p[0] / p[2] if p[2] > 1e-6 else w / 2
    u0 = int(np.clip(round(u - keep / 2), 0, w - keep))
    return u0, u0 + keep


def _strided(cloud: PointCloud, n: int) -> PointCloud:
    """At most `n` points, evenly strided: ICP on a few thousand points converges as on all of them."""
    if len(cloud) <= n:
        return cloud
    return cloud.select(np.linspace(0, len(cloud) - 1, n).astype(np.int64))


def _in_cube(points: NDArray[np.float64], center: NDArray[np.float64], side_m: float) -> NDArray[np.bool_]:
    return np.all(np.abs(points - center) <= side_m / 2, axis=1)


def perceive(low: RGBDFrame, high: RGBDFrame, detect: Any, segmenter: Any, settings: DexPerceptionSettings,
             look_at_m: NDArray[np.float64], timings_s: dict[str, float]) -> DexObservation:
    """The points and filter modules on one pair of frames (the input module read them).
    `detect(crop, (u0, u1))` finds hands in the crop of the low image's columns [u0, u1) (the
    columns name the crop, so that a stream detector keeps one memory per region of interest)."""
    s = settings
    t0 = time.perf_counter()
    # The half around where offers are expected first; a giver elsewhere (the lateral position)
    # is looked for in the image's left and then right half.
    w = low.intrinsics.width_px
    keep = roi_columns(low, look_at_m, s.roi_fraction)
    detections: list[Any] = []
    for u0, u1 in dict.fromkeys([keep, (0, keep[1] - keep[0]), (w - (keep[1] - keep[0]), w)]):
        detections = [from_crop(d, u0) for d in detect(np.ascontiguousarray(low.rgb[:, u0:u1]), (u0, u1))]
        if detections:
            break
    if not detections:
        raise PerceptionError("no hand in the low camera's regions of interest")
    best = max(detections, key=lambda d: d.score)
    hand_obs = estimate_hand_pose(best, low)
    roi = np.zeros(low.depth_m.shape, dtype=bool)
    roi[:, u0:u1] = True
    mask = segmenter.object_mask(low, hand_obs) & roi
    if not mask.any():
        raise PerceptionError("no object pixels next to the hand")
    obj_box = object_box(mask)
    _, hand_box = giving_hand(detections, obj_box, (low.intrinsics.height_px, w))
    coarse = coarse_points(low, hand_box, obj_box, s.skin)
    timings_s["points"] = timings_s.get("points", 0.0) + time.perf_counter() - t0

    t1 = time.perf_counter()
    # The cube sits where the handover is: around the giver's hand (skin points, never the
    # background), else around the coarse object. The object box of a thin object is mostly
    # background, whose points the cube leaves out of both clouds.
    hand_ok = len(coarse.hand) >= 10
    center = np.median((coarse.hand if hand_ok else coarse.object).points_m, axis=0)
    scene = cloud_from_frame(high, in_world=True, with_colors=False)
    scene = scene.select(_in_cube(scene.points_m, center, s.cube_side_m))
    hand, obj, fitness = coarse.hand, coarse.object.select(_in_cube(coarse.object.points_m, center, s.cube_side_m)), None
    if len(obj) == 0:
        raise PerceptionError("no coarse object points within the cube around the giver's hand")
    if s.icp:
        low_cloud = cloud_from_frame(low, in_world=True, with_colors=False)
        low_cloud = low_cloud.select(_in_cube(low_cloud.points_m, center, s.cube_side_m))
        try:
            reg = icp(_strided(low_cloud, ICP_POINTS), _strided(scene, ICP_POINTS), method="point-to-point",
                      max_correspondence_m=s.icp_max_correspondence_m, max_iterations=30)
        except HandoverkitError:
            reg = None  # too few points in the cube: the calibration stands as it is
        if reg is not None and reg.fitness > 0.3:
            fitness = reg.fitness
            hand = hand.transformed(reg.T_target_source, "world") if len(hand) else hand
            obj = obj.transformed(reg.T_target_source, "world")
    precise = extract_object_points(scene, hand if len(hand) else PointCloud(points_m=np.zeros((0, 3)), frame="world"),
                                    obj, radius_m=s.radius_m, n_samples=s.fps_points)
    timings_s["filter"] = timings_s.get("filter", 0.0) + time.perf_counter() - t1
    if len(precise) < s.min_object_points:
        raise PerceptionError(f"only {len(precise)} precise object points (at least {s.min_object_points} needed): "
                              "the object is hidden by the hand or out of the high camera's view")
    return DexObservation(hand_points_m=hand.points_m, coarse_object_m=obj.points_m, object_points_m=precise.points_m,
                          high_camera_m=np.asarray(high.T_world_camera.position_m, float),
                          hand_box=hand_box,
                          object_box=obj_box, roi_u=(u0, u1), icp_fitness=fitness, timings_s=dict(timings_s))



class DexPerception:
    """One episode's perception: MediaPipe's single-image detector under one hand search per region
    of interest (perception/hand_search.py), the object segmenter, and each module's wall time
    summed over the frames (`timings_s`, the seed's Table III; `input` is the caller's)."""

    def __init__(self, config: DexterousAhgConfig) -> None:
        self.config = config
        self.detectors = HandDetectors(tracking=False)
        self.searches: dict[tuple[int, int], HandSearch] = {}  # one per region of interest
        self.segmenter = make_segmenter(config.segmenter)
        self.timings_s: dict[str, float] = {m: 0.0 for m in MODULES}

    def close(self) -> None:
        self.detectors.close()

    def detect(self, crop: NDArray[np.uint8], roi: tuple[int, int]) -> list[Any]:
        if roi not in self.searches:
            self.searches[roi] = HandSearch(self.detectors.detect_single, self.config.hand_search)
        return self.searches[roi].detect(crop)

    def look(self, low: RGBDFrame, high: RGBDFrame) -> DexObservation:
        """`perceive` on one pair of frames (PerceptionError: nothing to plan from in them)."""
        cfg = self.config
        return perceive(low, high, self.detect, self.segmenter, cfg.perception, np.asarray(cfg.search_point_m, float),
                        self.timings_s)


__all__ = ["DexObservation", "DexPerception", "perceive", "roi_columns"]
