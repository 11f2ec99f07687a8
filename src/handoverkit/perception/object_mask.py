"""The object's mask and points near the hand (the soft-handover seed, 004, III-A2 and Algorithm 1).

1. A cube of side `cube_side_m`, centred on the hand position and aligned with the hand frame,
   is projected into the image; the bounding rectangle of its 8 projected corners is the region
   where instance segmentation runs (the seed segments that crop with YOLOv8).
2. `algorithm1_object_mask` is the seed's Algorithm 1 verbatim, over any instance segmenter's
   output (a list of `InstanceMask`, each a boolean mask with a class label; masks may be
   full-image or crop-sized): the OR of the object-class masks holding fewer than 15 hand
   keypoints (a mask with >= 15 keypoints is the hand, misclassified); if there are no
   object-class masks, the inverse of the OR of the hand-class masks; else empty.
3. `model_free_object_mask` needs no segmenter, for comparison: the depth pixels inside the cube
   that lie on the camera's side of the hand plane by more than a margin, are not skin-coloured
   (YCbCr) and are not near a 3D hand keypoint.
4. `object_cloud` deprojects a mask's depth pixels; by default it keeps only points inside the 3D
   cube, which the seed does not say, but without it the inverse-hand-mask branch would keep the
   background of the whole crop; and it removes statistical outliers (flying pixels at the
   object's silhouette), also an addition to the seed.

Cube side default, 0.30 m: the hand position sits at the knuckles, about 10 cm from the wrist and
9-10 cm from the fingertips of an adult hand, and a handed-over object on the palm rises up to
about 15 cm above it; a 30 cm cube (+-15 cm) holds both. The seed gives no number.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.observations import HandObservation, PointCloud
from handoverkit.perception.pointcloud import (
    deproject_pixels,
    depth_to_points,
    largest_cluster,
    near_mask,
    remove_statistical_outliers,
)
from handoverkit.perception.skin import SkinThresholds, is_skin, skin_mask

CUBE_SIDE_M = 0.30
MIN_HAND_KEYPOINTS = 15  # seed 004, Algorithm 1, line 5
HAND_LABELS = ("hand", "person")


@dataclass(frozen=True, kw_only=True)
class InstanceMask:
    """One instance from a segmenter: a boolean mask (full image or crop-sized), class label, score."""

    mask: NDArray[np.bool_]
    label: str
    score: float = 1.0

    def __post_init__(self) -> None:
        m = np.asarray(self.mask)
        if m.ndim != 2:
            raise ConfigError(f"an instance mask must be 2-D, got shape {m.shape}")
        object.__setattr__(self, "mask", m.astype(bool))


@dataclass(frozen=True, kw_only=True)
class ImageRegion:
    """Pixel rectangle [u0, u1) x [v0, v1) (columns, rows)."""

    u0: int
    v0: int
    u1: int
    v1: int

    @property
    def shape(self) -> tuple[int, int]:
        return self.v1 - self.v0, self.u1 - self.u0

    @property
    def slices(self) -> tuple[slice, slice]:
        """Index an image with these: `image[region.slices]` is the crop."""
        return slice(self.v0, self.v1), slice(self.u0, self.u1)

    def to_mask(self, shape: tuple[int, ...]) -> NDArray[np.bool_]:
        m = np.zeros(shape, dtype=bool)
        m[self.slices] = True
        return m


def cube_corners_camera(hand: HandObservation, side_m: float = CUBE_SIDE_M) -> NDArray[np.float64]:
    """8 x 3 corners (camera frame) of the cube centred on the hand, aligned with the hand frame."""
    if not 0.0 < side_m <= 2.0:
        raise ConfigError(f"cube side must be in (0, 2] m, got {side_m}")
    s = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], dtype=float) * side_m / 2
    T = hand.T_camera_hand
    return s @ T.rotation.T + np.asarray(T.position_m)


def inside_cube(points_camera_m: NDArray, hand: HandObservation, side_m: float = CUBE_SIDE_M) -> NDArray[np.bool_]:
    """Which camera-frame points lie inside the hand's cube."""
    T = hand.T_camera_hand
    local = (np.atleast_2d(points_camera_m) - np.asarray(T.position_m)) @ T.rotation
    return np.all(np.abs(local) <= side_m / 2, axis=1)


def cube_region(hand: HandObservation, intrinsics: CameraIntrinsics, side_m: float = CUBE_SIDE_M) -> ImageRegion:
    """The image rectangle onto which the hand's cube projects, clipped to the image."""
    corners = cube_corners_camera(hand, side_m)
    if np.any(corners[:, 2] <= 1e-3):
        raise PerceptionError(f"the {side_m:.2f} m cube around the hand reaches behind the camera "
                              f"(hand {hand.position_camera_m[2]:.2f} m away); use a smaller cube_side_m")
    px = intrinsics.project(corners)
    u0, v0 = np.floor(px.min(axis=0)).astype(int)
    u1, v1 = np.ceil(px.max(axis=0)).astype(int) + 1
    w, h = intrinsics.width_px, intrinsics.height_px
    region = ImageRegion(u0=max(0, u0), v0=max(0, v0), u1=min(w, u1), v1=min(h, v1))
    if region.u1 <= region.u0 or region.v1 <= region.v0:
        raise PerceptionError("the cube around the hand projects outside the image")
    return region


def _full_mask(inst: InstanceMask, region: ImageRegion, shape: tuple[int, ...]) -> NDArray[np.bool_]:
    if inst.mask.shape == shape:
        return inst.mask & region.to_mask(shape)
    if inst.mask.shape == region.shape:
        full = np.zeros(shape, dtype=bool)
        full[region.slices] = inst.mask
        return full
    raise ConfigError(f"instance mask {inst.label!r} is {inst.mask.shape}; accepted: the image {shape} "
                      f"or the cube region's crop {region.shape}")


def keypoints_in_mask(mask: NDArray[np.bool_], keypoints_px: NDArray) -> int:
    """How many keypoints (rounded to the nearest pixel) fall on True pixels of `mask`."""
    kp = np.rint(np.asarray(keypoints_px, dtype=float)).astype(int)
    h, w = mask.shape
    ok = (kp[:, 0] >= 0) & (kp[:, 0] < w) & (kp[:, 1] >= 0) & (kp[:, 1] < h)
    return int(mask[kp[ok, 1], kp[ok, 0]].sum())


def algorithm1_object_mask(instances: list[InstanceMask], keypoints_px: NDArray, region: ImageRegion,
                           image_shape: tuple[int, ...], *, min_hand_keypoints: int = MIN_HAND_KEYPOINTS,
                           hand_labels: tuple[str, ...] = HAND_LABELS) -> NDArray[np.bool_]:
    """Seed 004, Algorithm 1, over the instances inside the cube's region (output full-image, zero
    outside the region). Labels in `hand_labels` are hand masks; every other label is an object."""
    roi = region.to_mask(image_shape)
    obj_masks = [_full_mask(i, region, image_shape) for i in instances if i.label not in hand_labels]
    hand_masks = [_full_mask(i, region, image_shape) for i in instances if i.label in hand_labels]
    obj_mask = np.zeros(image_shape, dtype=bool)
    if obj_masks:
        for mask in obj_masks:
            if keypoints_in_mask(mask, keypoints_px) < min_hand_keypoints:
                obj_mask |= mask
    elif hand_masks:
        hand_mask = np.zeros(image_shape, dtype=bool)
        for mask in hand_masks:
            hand_mask |= mask
        obj_mask = ~hand_mask & roi
    return obj_mask


@dataclass(frozen=True, kw_only=True)
class ModelFreeConfig:
    """What counts as hand in the model-free object mask; each test can be switched off."""

    cube_side_m: float = CUBE_SIDE_M
    # Points this far on the camera's side of the hand plane may be object (8 mm: 12 mm lost the
    # marker and the badge holder lying flat on the palm; the skin test and the keypoints keep the hand out).
    above_plane_m: float = 0.008
    use_skin: bool = True
    # Skin-coloured pixels this far above the hand plane are kept: an open hand does not reach so
    # high, and a brown plush toy or a cardboard box would otherwise vanish with the skin.
    skin_max_height_m: float = 0.03
    skin: SkinThresholds = SkinThresholds()
    keypoint_radius_m: float = 0.012  # points this close to a 3D hand keypoint are hand; 0 = off

    def __post_init__(self) -> None:
        if not 0.0 < self.cube_side_m <= 2.0:
            raise ConfigError(f"cube_side_m must be in (0, 2] m, got {self.cube_side_m}")
        if not 0.0 <= self.above_plane_m <= 0.1:
            raise ConfigError(f"above_plane_m must be in [0, 0.1] m, got {self.above_plane_m}")
        if not 0.0 <= self.skin_max_height_m <= 0.5:
            raise ConfigError(f"skin_max_height_m must be in [0, 0.5] m, got {self.skin_max_height_m}")
        if not 0.0 <= self.keypoint_radius_m <= 0.05:
            raise ConfigError(f"keypoint_radius_m must be in [0, 0.05] m, got {self.keypoint_radius_m}")


def model_free_object_mask(frame: RGBDFrame, hand: HandObservation,
                           config: ModelFreeConfig = ModelFreeConfig()) -> NDArray[np.bool_]:
    """H x W mask of depth pixels inside the hand's cube that are not hand (see the module docstring).

    Worked out on the cube's image region without deprojecting it: a pixel's coordinate along a
    hand axis a is depth * (a . ray(u, v)) - a . p, and a . ray is a sum of a column and a row
    term, so each test is a few array operations on the crop; the skin test and the keypoints then
    run on the few pixels left (a tenth of the time of deprojecting ~100 000 points)."""
    region = cube_region(hand, frame.intrinsics, config.cube_side_m)
    k = frame.intrinsics
    z = np.asarray(frame.depth_m, dtype=np.float64)[region.slices]
    valid = np.isfinite(z) & (z > 0)
    z = np.where(valid, z, 0.0)
    ray_u = (np.arange(region.u0, region.u1, dtype=np.float64) - k.cx_px) / k.fx_px
    ray_v = (np.arange(region.v0, region.v1, dtype=np.float64) - k.cy_px) / k.fy_px
    T = hand.T_camera_hand
    R, p = T.rotation, np.asarray(T.position_m, dtype=np.float64)
    half = config.cube_side_m / 2

    def along(j: int) -> NDArray[np.float64]:
        return z * (R[0, j] * ray_u[None, :] + R[1, j] * ray_v[:, None] + R[2, j]) - float(R[:, j] @ p)

    height = along(2)
    keep = valid & (height > config.above_plane_m) & (height <= half)
    for j in (0, 1):
        keep &= np.abs(along(j)) <= half
    if config.use_skin:
        if config.skin.opening_px > 1:  # the opening needs the pixels' neighbours: the whole crop
            skin = skin_mask(np.ascontiguousarray(frame.rgb[region.slices]), config.skin)
            keep &= ~skin | (height > config.skin_max_height_m)
        else:
            low = np.nonzero(keep & (height <= config.skin_max_height_m))
            keep[low] = ~is_skin(frame.rgb[region.slices][low], config.skin)
    rows, cols = np.nonzero(keep)
    if config.keypoint_radius_m > 0 and hand.keypoint_valid.any() and len(rows):
        pts = deproject_pixels(cols + region.u0, rows + region.v0, z[rows, cols], k)
        near = near_mask(pts, hand.keypoints_camera_m[hand.keypoint_valid], config.keypoint_radius_m)
        rows, cols = rows[~near], cols[~near]
    mask = np.zeros(frame.depth_m.shape, dtype=bool)
    mask[rows + region.v0, cols + region.u0] = True
    return mask


def object_cloud(frame: RGBDFrame, mask: NDArray[np.bool_], hand: HandObservation | None = None, *,
                 cube_side_m: float = CUBE_SIDE_M, outlier_k: int = 10, outlier_std_ratio: float = 2.0,
                 cluster_radius_m: float = 0.01) -> PointCloud:
    """The object's points (camera frame) from the mask's valid depth pixels; with `hand`, only those
    inside the hand's cube. Statistical outlier removal (`outlier_k` neighbours, `outlier_std_ratio`;
    `outlier_k=0` turns it off) then drops the flying pixels a depth camera reports along the
    object's silhouette, which would otherwise stretch the box by centimetres, and only the largest
    Euclidean cluster (`cluster_radius_m`; 0 turns it off) is kept: stray patches of background
    or hand that passed the mask are not the object."""
    pts, rows, cols = depth_to_points(frame.depth_m, frame.intrinsics, mask)
    if hand is not None:
        keep = inside_cube(pts, hand, cube_side_m)
        pts, rows, cols = pts[keep], rows[keep], cols[keep]
    cloud = PointCloud(points_m=pts, frame=frame.camera_name, colors_rgb=frame.rgb[rows, cols])
    if outlier_k > 0:
        cloud = remove_statistical_outliers(cloud, k=outlier_k, std_ratio=outlier_std_ratio)
    return largest_cluster(cloud, radius_m=cluster_radius_m) if cluster_radius_m > 0 else cloud


__all__ = ["CUBE_SIDE_M", "HAND_LABELS", "ImageRegion", "InstanceMask", "MIN_HAND_KEYPOINTS", "ModelFreeConfig",
           "algorithm1_object_mask", "cube_corners_camera", "cube_region", "inside_cube", "keypoints_in_mask",
           "model_free_object_mask", "object_cloud"]
