"""The dexterous seed's point modules (002, section V): hand and object boxes with the idle hand
filtered out, skin segmentation inside the boxes, coarse hand and object points from the
low-precision camera, and the precise object points from the high-precision camera.

The seed's hand-object detector is a network trained on a large hand-object data set that cannot
be had here. Its two outputs are rebuilt from what this project has: a hand box is the box of a
MediaPipe detection's keypoints, grown by a margin (a detector's box covers the whole hand, the
keypoints only its skeleton); the object box is the box of an object mask (from the learned
segmenter or the model-free mask). As in the seed, redundant hand boxes are dropped by the
distance between the centres of the hand and object boxes: the giving hand is the one at the
object.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.observations import PointCloud
from handoverkit.perception.hands_mediapipe import HandDetection
from handoverkit.perception.pointcloud import cloud_from_frame, extract_object_points
from handoverkit.perception.skin import SkinThresholds, skin_mask

HAND_BOX_MARGIN = 0.15  # of the keypoints' box size, on every side
MAX_HAND_OBJECT_DISTANCE_PX = 200.0  # a hand whose box centre is farther from the object's is idle


@dataclass(frozen=True, kw_only=True)
class Box2D:
    """Pixel box [u0, u1) x [v0, v1)."""

    u0: int
    v0: int
    u1: int
    v1: int

    def __post_init__(self) -> None:
        if not (self.u1 > self.u0 and self.v1 > self.v0):
            raise ConfigError(f"an image box needs u1 > u0 and v1 > v0, got {self}")

    @property
    def center_px(self) -> NDArray[np.float64]:
        return np.array([(self.u0 + self.u1) / 2, (self.v0 + self.v1) / 2])

    def mask(self, shape: tuple[int, ...]) -> NDArray[np.bool_]:
        m = np.zeros(shape, dtype=bool)
        m[max(0, self.v0):self.v1, max(0, self.u0):self.u1] = True
        return m

    @staticmethod
    def around(points_px: NDArray, shape: tuple[int, int], margin: float = 0.0) -> Box2D:
        p = np.asarray(points_px, dtype=float)
        lo, hi = p.min(axis=0), p.max(axis=0)
        grow = margin * (hi - lo)
        h, w = shape
        u0, v0 = np.floor(np.maximum(lo - grow, 0)).astype(int)
        u1, v1 = np.ceil(np.minimum(hi + grow + 1, [w, h])).astype(int)
        return Box2D(u0=int(u0), v0=int(v0), u1=int(u1), v1=int(v1))


def object_box(mask: NDArray[np.bool_]) -> Box2D:
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        raise PerceptionError("the object mask is empty: no object box")
    return Box2D(u0=int(cols.min()), v0=int(rows.min()), u1=int(cols.max()) + 1, v1=int(rows.max()) + 1)


def giving_hand(detections: list[HandDetection], obj: Box2D, shape: tuple[int, int], *,
                max_distance_px: float = MAX_HAND_OBJECT_DISTANCE_PX) -> tuple[HandDetection, Box2D]:
    """The hand at the object, and its box; the others are idle hands (seed 002, Fig. 6)."""
    if not detections:
        raise PerceptionError("no hand detected")
    boxes = [Box2D.around(d.keypoints_px, shape, HAND_BOX_MARGIN) for d in detections]
    dist = [float(np.linalg.norm(b.center_px - obj.center_px)) for b in boxes]
    i = int(np.argmin(dist))
    if dist[i] > max_distance_px:
        raise PerceptionError(f"no hand near the object (nearest box centre {dist[i]:.0f} px away, "
                              f"at most {max_distance_px:.0f} px accepted)")
    return detections[i], boxes[i]


@dataclass(frozen=True, kw_only=True)
class CoarsePoints:
    hand: PointCloud  # world frame
    object: PointCloud  # world frame
    hand_box: Box2D
    object_box: Box2D


def coarse_points(frame: RGBDFrame, hand_box: Box2D, obj_box: Box2D,
                  skin: SkinThresholds = SkinThresholds()) -> CoarsePoints:
    """Seed 002, V-A: skin pixels in the hand box are the hand; in the object box, the pixels that
    are not skin are the object. Both deprojected through the (low-precision) frame's depth."""
    shape = frame.depth_m.shape
    is_skin = skin_mask(frame.rgb, skin)
    hand = cloud_from_frame(frame, hand_box.mask(shape) & is_skin, in_world=True)
    obj = cloud_from_frame(frame, obj_box.mask(shape) & ~is_skin, in_world=True)
    if len(obj) == 0:
        raise PerceptionError("the object box holds no depth points that are not skin")
    return CoarsePoints(hand=hand, object=obj, hand_box=hand_box, object_box=obj_box)


def precise_object_points(high: RGBDFrame | PointCloud, coarse: CoarsePoints, *, radius_m: float = 0.03,
                          n_samples: int = 256) -> PointCloud:
    """Seed 002, V-B: from the high-precision camera's cloud (world frame), the points within 3 cm
    of the coarse object points and not within 3 cm of the coarse hand points, both queries
    reduced to 256 points by farthest-point sampling."""
    scene = high if isinstance(high, PointCloud) else cloud_from_frame(high, in_world=True)
    hand = coarse.hand if len(coarse.hand) else PointCloud(points_m=np.zeros((0, 3)), frame="world")
    return extract_object_points(scene, hand, coarse.object, radius_m=radius_m, n_samples=n_samples)
