"""What the soft open-palm pipelines perceive (seed 004, III-A): on every frame of one camera, the
perception chain (MediaPipe keypoints, hand plane, object mask, points, box on the hand plane,
perception/chain.py), its box in the world, smoothed and watched until it is stable (the seed's
"volume and position stop changing", perception/box.py), and the giver's hand frame.

Sparse frames (a thin or dark object on the palm) pool their points over a few frames of a still
hand (perception/point_pool.py) and the box is fitted to them all. Nothing here moves the robot.
"""
from __future__ import annotations

from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover import PerceptionSnapshot
from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import PerceptionError
from handoverkit.core.observations import HandObservation, OrientedBox, PointCloud
from handoverkit.perception.box import BoxStabilityMonitor, box_on_hand_plane
from handoverkit.perception.chain import ChainConfig, ChainResult, run_chain
from handoverkit.perception.hand_detectors import HandDetectors
from handoverkit.perception.hand_search import HandSearch
from handoverkit.perception.point_pool import PointPool
from handoverkit.perception.segmenter import make_segmenter
from handoverkit.pipelines.soft_open_palm.config import SoftHandoverConfig
from handoverkit.pipelines.soft_open_palm.grasp import box_to_world


class SoftPerception:
    """One episode's perception: `update(frame)` per frame; `box` (world), `hand_x_world` and
    `hand_points_world` once a box was found; `last_failure`, `last_perception` and `trace` for
    the spine and the reports."""

    def __init__(self, config: SoftHandoverConfig, chain: ChainConfig | None = None) -> None:
        cfg = config
        self.chain_config = chain or ChainConfig()
        # One hand followed: with two, MediaPipe looks for the second with the palm detector on every frame.
        self.detectors = HandDetectors(tracking=cfg.mediapipe_tracking)
        self.hands = HandSearch(self.detectors.detect_stream, cfg.hand_search, window_detect=self.detectors.detect_single)
        self.segmenter = make_segmenter(cfg.segmenter)
        self.monitor = BoxStabilityMonitor(cfg.stability)
        self.pool = PointPool(below_points=cfg.accumulate_below_points, frames=cfg.accumulate_frames,
                              still_m=cfg.accumulate_hand_still_m)
        self.last_failure = "no frame yet"
        self.last_perception: PerceptionSnapshot | None = None
        self.box: OrientedBox | None = None  # the smoothed world box of the last frame that had one
        self.hand_x_world: NDArray[np.float64] | None = None
        self.hand_points_world: list[NDArray[np.float64]] = []  # the hand frame's origin, on the palm, per frame with a box
        self.trace: list[Any] = []

    def close(self) -> None:
        self.detectors.close()

    def update(self, frame: RGBDFrame) -> bool:
        """One frame: True once the box is stable."""
        res = run_chain(frame, self.hands.detect, self.segmenter, self.chain_config)
        if res.box is not None:
            self.last_perception = PerceptionSnapshot(frames=(frame,), chain=res)  # what the grasp was planned from
        box = self.pooled_box(frame, res)
        if box is None and res.box is not None:
            box = box_to_world(res.box, frame.T_world_camera)
        stable = self.monitor.update(box)
        if box is None:
            failure = cast(tuple[str, str], res.failure)  # set when there is no box
            if failure[0] == "object_mask":  # nothing on that hand: a zoomed window's false hand
                self.hands.reject()
            self.last_failure = f"{failure[0]}: {failure[1]}"
            return False
        self.trace.append({"t_s": frame.timestamp_s, "box_center_m": [float(v) for v in box.center_m],
                           "box_extent_m": [float(v) for v in box.extent_m]})
        # a box found: the monitor has one to smooth, and the chain a hand
        self.box = cast(OrientedBox, self.monitor.smoothed_box)
        hand = cast(HandObservation, res.hand)
        self.hand_x_world = frame.T_world_camera.rotation @ hand.T_camera_hand.rotation[:, 0]
        self.hand_points_world = (self.hand_points_world + [frame.T_world_camera.transform_points(np.asarray(hand.T_camera_hand.position_m))])[-10:]
        self.last_failure = "box found, not yet stable"
        return stable

    def pooled_box(self, frame: RGBDFrame, res: ChainResult) -> OrientedBox | None:
        """The world box of this and the earlier sparse frames' object points (see
        SoftHandoverConfig.accumulate_below_points), or None when this frame is not sparse or all
        of them are still too few; a frame with enough points of its own starts afresh."""
        if res.object_points is None or res.hand is None:  # no hand or no mask: nothing to add
            return None
        T_world_hand = frame.T_world_camera.compose(res.hand.T_camera_hand)
        points = self.pool.add(np.asarray(T_world_hand.position_m), frame.T_world_camera.transform_points(res.object_points.points_m))
        if points is None:
            return None
        cloud = PointCloud(points_m=points, frame="world")
        try:
            return box_on_hand_plane(cloud, T_world_hand, method=self.chain_config.box_method,
                                     complete_hidden_side=self.chain_config.complete_hidden_side,
                                     viewpoint_m=np.asarray(frame.T_world_camera.position_m))
        except PerceptionError:
            return None


__all__ = ["SoftPerception"]
