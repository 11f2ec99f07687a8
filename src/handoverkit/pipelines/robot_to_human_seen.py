"""What the robot-to-human pipeline perceived, kept for reports (`PerceptionSnapshot.detail`): the
object estimate, the affordance map it came from, the fitted source cloud, and, once the
presentation is planned, the laser scan with the receiver. Nothing here is read by control."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan


@dataclass(frozen=True, kw_only=True)
class ObjectEstimate:
    """What perception found: the labelled points seen and the pose of the matched source."""

    points_m: NDArray[np.float64]  # N x 3 world, the object's observed points
    labels: NDArray[np.uint8]  # N UMD ids
    labels_present: frozenset[int]
    T_world_object: Pose  # the source cloud's object frame (handle at -x, opening at +z)
    source: str


@dataclass(frozen=True, kw_only=True)
class R2HSeen:
    """One look of the table camera and what the pipeline made of it (world frame)."""

    estimate: ObjectEstimate
    affordance_px: NDArray[np.uint8]  # H x W UMD ids of the frame, 0 outside the segmenter's crop
    crop_px: tuple[int, int, int, int]  # the segmenter's crop: u0, v0, u1, v1 (end exclusive)
    model_points_m: NDArray[np.float64] | None = None  # M x 3 world: the source cloud at the fitted pose (None: container geometry)
    model_labels: NDArray[np.uint8] | None = None  # M UMD ids of the source cloud
    # Set when the presentation is planned (after the pick): the sweep and what was found in it.
    scan: LaserScan | None = None
    receiver_m: NDArray[np.float64] | None = None  # (2,) world x, y of the receiver
    handover_location_m: NDArray[np.float64] | None = None  # (3,) world, where the object's centre is presented


__all__ = ["ObjectEstimate", "R2HSeen"]
