"""The whole soft-handover perception chain on one RGB-D frame, stage by stage, with timings.

keypoints (MediaPipe) -> hand pose and plane -> cube region -> object mask (the learned segmenter
through Algorithm 1, or the model-free mask) -> object points -> oriented box on the hand plane.

Nothing here reads ground truth. A stage that cannot produce its output ends the chain with a
typed `failure` (the stage and the reason) instead of raising, so a caller running at camera
rate can simply wait for the next frame; the outputs of the stages that did run are kept.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.geometry import Pose
from handoverkit.core.observations import HandObservation, OrientedBox, PointCloud
from handoverkit.perception.box import box_on_hand_plane
from handoverkit.perception.hand_pose import HandPoseConfig, estimate_hand_pose
from handoverkit.perception.hands_mediapipe import HandDetection
from handoverkit.perception.object_mask import CUBE_SIDE_M, ImageRegion, cube_region, object_cloud
from handoverkit.perception.segmenter import ModelFreeSegmenter, ObjectSegmenter


@dataclass(frozen=True, kw_only=True)
class ChainConfig:
    """`complete_hidden_side`: deepen the box on the side the camera cannot see
    (`box.box_on_hand_plane`; off: the seed's box). `refine_hand`: once the object mask is
    known, fit the hand plane again without the keypoints that lie on the object (a grasped
    object in front of the palm lends them its depth); kept only if enough palm keypoints remain."""

    hand: HandPoseConfig = field(default_factory=HandPoseConfig)
    cube_side_m: float = CUBE_SIDE_M
    box_method: str = "plane-pca"
    complete_hidden_side: bool = False
    refine_hand: bool = False

    def __post_init__(self) -> None:
        if not 0.05 <= self.cube_side_m <= 1.0:
            raise ConfigError(f"cube_side_m must be in [0.05, 1] m, got {self.cube_side_m}")


@dataclass(kw_only=True)
class ChainResult:
    detection: HandDetection | None = None
    hand: HandObservation | None = None
    region: ImageRegion | None = None
    object_mask: NDArray[np.bool_] | None = None
    object_points: PointCloud | None = None
    box: OrientedBox | None = None  # camera frame
    failure: tuple[str, str] | None = None  # (stage, reason)
    timings_ms: dict[str, float] = field(default_factory=dict)

    # ---- the results in the world frame, given the camera's pose (frame.T_world_camera) --------
    def box_world(self, T_world_camera: Pose) -> OrientedBox | None:
        return None if self.box is None else self.box.transformed(T_world_camera, "world")

    def hand_world(self, T_world_camera: Pose) -> Pose | None:
        """The hand frame (z: the hand-plane normal) in the world."""
        return None if self.hand is None else T_world_camera.compose(self.hand.T_camera_hand)

    def object_points_world(self, T_world_camera: Pose) -> NDArray[np.float64] | None:
        return None if self.object_points is None else T_world_camera.transform_points(self.object_points.points_m)

    @property
    def ok(self) -> bool:
        return self.failure is None

    def summary(self) -> dict:
        """JSON-friendly: what was found, in the camera frame, and the time per stage."""
        failure = cast(tuple[str, str], self.failure)  # None exactly when ok
        out: dict = {"ok": self.ok, "failure": None if self.ok else {"stage": failure[0], "reason": failure[1]},
                     "timings_ms": {k: round(v, 2) for k, v in self.timings_ms.items()}}
        if self.hand is not None:
            h = self.hand
            out["hand"] = {"position_camera_m": [round(float(v), 4) for v in h.position_camera_m],
                           "normal_camera": [round(float(v), 4) for v in h.normal_camera],
                           "quat_wxyz_camera": [round(float(v), 5) for v in h.T_camera_hand.quat_wxyz],
                           "handedness": h.handedness, "score": round(float(h.score), 3),
                           "plane_residual_m": round(float(h.plane_residual_m), 4),
                           "position_source": h.position_source}
        if self.object_mask is not None:
            out["object_mask_pixels"] = int(self.object_mask.sum())
        if self.object_points is not None:
            out["object_points"] = len(self.object_points)
        if self.box is not None:
            out["box"] = {"center_camera_m": [round(float(v), 4) for v in self.box.center_m],
                          "extent_m": [round(float(v), 4) for v in self.box.extent_m],
                          "axes_camera": np.round(self.box.R_frame_box, 4).tolist()}
        return out


def _refined_hand(res: ChainResult, frame: RGBDFrame, config: ChainConfig) -> HandObservation:
    try:
        return estimate_hand_pose(res.detection, frame, config.hand, not_hand=res.object_mask)
    except PerceptionError:
        return cast(HandObservation, res.hand)  # refined only once a hand was found


def pick_hand(detections: list[HandDetection]) -> HandDetection | None:
    """The giving hand when several are seen: the highest-scoring one (a policy on top may prefer
    the nearest, as the dexterous seed filters the idle hand by distance)."""
    return max(detections, key=lambda d: d.score) if detections else None


def run_chain(frame: RGBDFrame, detect: Callable[[NDArray[np.uint8]], list[HandDetection]],
              segmenter: ObjectSegmenter | None = None, config: ChainConfig = ChainConfig()) -> ChainResult:
    """`segmenter`: any of perception.segmenter.SEGMENTERS (default: the model-free mask)."""
    segmenter = segmenter if segmenter is not None else ModelFreeSegmenter()
    res = ChainResult()
    stage = ""

    def timed(name: str, fn):
        nonlocal stage
        stage = name
        t = time.perf_counter()
        try:
            return fn()
        finally:
            res.timings_ms[name] = 1000 * (time.perf_counter() - t)

    def mask() -> NDArray[np.bool_]:
        hand = cast(HandObservation, res.hand)  # the stages before found one
        res.region = cube_region(hand, frame.intrinsics, config.cube_side_m)
        m = segmenter.object_mask(frame, hand)
        if not m.any():
            raise PerceptionError("no object pixels in the region around the hand")
        return m

    t0 = time.perf_counter()
    try:
        res.detection = timed("keypoints", lambda: pick_hand(detect(frame.rgb)))
        res.hand = timed("hand_pose", lambda: estimate_hand_pose(res.detection, frame, config.hand))
        res.object_mask = timed("object_mask", mask)
        if config.refine_hand:
            res.hand = timed("hand_refine", lambda: _refined_hand(res, frame, config))
        res.object_points = timed("object_points", lambda: object_cloud(frame, res.object_mask, res.hand,
                                                                        cube_side_m=config.cube_side_m))
        res.box = timed("box", lambda: box_on_hand_plane(res.object_points, res.hand.T_camera_hand,
                                                         method=config.box_method,
                                                         complete_hidden_side=config.complete_hidden_side))
    except PerceptionError as exc:
        res.failure = (stage, str(exc))
    res.timings_ms["total"] = 1000 * (time.perf_counter() - t0)
    return res
