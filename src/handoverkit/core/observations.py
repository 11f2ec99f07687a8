"""What perception hands on: point clouds, the observed hand and oriented object boxes.

All arrays are validated on construction (shape, dtype, no NaN or inf), copied into read-only
float64 arrays, so an observation cannot change after it is made. Frames are named by string
(`frame`, e.g. "world" or a camera name); a Pose `T_a_b` maps frame b into frame a
(see core/geometry.py; quaternions are (w, x, y, z)).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray

from handoverkit.core.errors import ObservationError
from handoverkit.core.geometry import Pose

NUM_HAND_KEYPOINTS = 21  # MediaPipe's order: wrist, thumb 1-4, index 5-8, middle 9-12, ring 13-16, little 17-20
FINGERTIPS = (4, 8, 12, 16, 20)


def _array(name: str, value: ArrayLike, shape: tuple[int | None, ...], dtype: DTypeLike = np.float64) -> NDArray[Any]:
    """`value` as a read-only array of `shape` (None = any length), finite if it is a float array."""
    try:
        a = np.array(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ObservationError(f"{name} must be an array of shape {shape}: {exc}") from None
    if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape)):
        want = " x ".join("N" if s is None else str(s) for s in shape)
        raise ObservationError(f"{name} must have shape {want}, got {a.shape}")
    if np.issubdtype(a.dtype, np.floating) and not np.all(np.isfinite(a)):
        raise ObservationError(f"{name} must hold finite numbers only (no NaN or inf)")
    a.setflags(write=False)
    return a


def _rotation(name: str, R: ArrayLike) -> NDArray[np.float64]:
    R = _array(name, R, (3, 3))
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ObservationError(f"{name} must be a proper rotation matrix (orthonormal, det +1)")
    return R


def _frame_name(frame: str) -> str:
    if not isinstance(frame, str) or not frame:
        raise ObservationError(f"frame must be a non-empty string, got {frame!r}")
    return frame


@dataclass(frozen=True, kw_only=True)
class PointCloud:
    """N points in metres in the named frame, with optional N x 3 uint8 RGB colours."""

    points_m: NDArray[np.float64]  # N x 3, metres, in `frame`
    frame: str
    colors_rgb: NDArray[np.uint8] | None = None  # N x 3, 0-255, or None

    def __post_init__(self) -> None:
        object.__setattr__(self, "points_m", _array("points_m", self.points_m, (None, 3)))
        object.__setattr__(self, "frame", _frame_name(self.frame))
        if self.colors_rgb is not None:
            c = _array("colors_rgb", self.colors_rgb, (len(self.points_m), 3), dtype=np.uint8)
            object.__setattr__(self, "colors_rgb", c)

    def __len__(self) -> int:
        return len(self.points_m)

    def select(self, index: NDArray[np.bool_] | NDArray[np.integer[Any]]) -> PointCloud:
        """The points picked by a boolean mask or an index array, colours kept."""
        c = None if self.colors_rgb is None else self.colors_rgb[index]
        return PointCloud(points_m=self.points_m[index], frame=self.frame, colors_rgb=c)

    def transformed(self, T_target_frame: Pose, target_frame: str) -> PointCloud:
        """The same points expressed in `target_frame`; `T_target_frame` maps this cloud's frame there."""
        R, t = T_target_frame.rotation, np.asarray(T_target_frame.position_m)
        return PointCloud(points_m=self.points_m @ R.T + t, frame=target_frame, colors_rgb=self.colors_rgb)

    @staticmethod
    def concatenate(clouds: list[PointCloud]) -> PointCloud:
        """One cloud from several in the same frame; colours kept only if every cloud has them."""
        if not clouds:
            raise ObservationError("concatenate needs at least one point cloud")
        frames = {c.frame for c in clouds}
        if len(frames) != 1:
            raise ObservationError(f"clouds to concatenate must share one frame, got {sorted(frames)}")
        colors = None
        if all(c.colors_rgb is not None for c in clouds):
            colors = np.concatenate([c.colors_rgb for c in clouds])
        return PointCloud(points_m=np.concatenate([c.points_m for c in clouds]), frame=clouds[0].frame,
                          colors_rgb=colors)


@dataclass(frozen=True, kw_only=True)
class HandObservation:
    """One hand seen by one camera.

    `T_camera_hand` is the hand frame in the camera's optical frame (z forward, x right, y down):
    origin at `position_camera_m`; z is the hand-plane normal, oriented toward the camera (the
    side of the plane the camera sees: for a palm-up hand under an overhead camera, the palm
    normal); x lies in the plane from the wrist (keypoint 0) toward the middle-finger knuckle
    (keypoint 9); y = z cross x.
    """

    keypoints_px: NDArray[np.float64]  # 21 x 2 pixel coordinates (x right, y down), MediaPipe order
    keypoints_camera_m: NDArray[np.float64]  # 21 x 3 in the camera's optical frame; zeros where invalid
    keypoint_valid: NDArray[np.bool_]  # (21,) True where a keypoint got a depth reading
    plane_inlier: NDArray[np.bool_]  # (21,) keypoints the hand plane was fitted to
    handedness: str  # as the detector reports it ("Left" / "Right")
    score: float  # detector score in [0, 1]
    position_camera_m: NDArray[np.float64]  # (3,) hand position (between middle and ring knuckles)
    T_camera_hand: Pose
    plane_residual_m: float  # RMS distance of the inlier keypoints to the fitted plane
    position_source: str = "depth"  # "depth" (read at the pixel) or "plane" (ray meets the hand plane)
    camera_name: str = "camera"

    def __post_init__(self) -> None:
        n = NUM_HAND_KEYPOINTS
        object.__setattr__(self, "keypoints_px", _array("keypoints_px", self.keypoints_px, (n, 2)))
        object.__setattr__(self, "keypoints_camera_m", _array("keypoints_camera_m", self.keypoints_camera_m, (n, 3)))
        object.__setattr__(self, "keypoint_valid", _array("keypoint_valid", self.keypoint_valid, (n,), bool))
        object.__setattr__(self, "plane_inlier", _array("plane_inlier", self.plane_inlier, (n,), bool))
        object.__setattr__(self, "position_camera_m", _array("position_camera_m", self.position_camera_m, (3,)))
        if np.any(self.plane_inlier & ~self.keypoint_valid):
            raise ObservationError("plane_inlier may only mark keypoints that are valid")
        if not 0.0 <= float(self.score) <= 1.0:
            raise ObservationError(f"score must be in [0, 1], got {self.score}")
        if not (np.isfinite(self.plane_residual_m) and self.plane_residual_m >= 0.0):
            raise ObservationError(f"plane_residual_m must be finite and >= 0, got {self.plane_residual_m}")
        if self.position_source not in ("depth", "plane"):
            raise ObservationError(f"position_source must be 'depth' or 'plane', got {self.position_source!r}")
        if not isinstance(self.T_camera_hand, Pose):
            raise ObservationError(f"T_camera_hand must be a Pose, got {type(self.T_camera_hand).__name__}")
        if not np.allclose(self.T_camera_hand.position_m, self.position_camera_m, atol=1e-9):
            raise ObservationError("T_camera_hand's origin must equal position_camera_m")

    @property
    def normal_camera(self) -> NDArray[np.float64]:
        """Unit hand-plane normal in the camera frame (the hand frame's z axis)."""
        return self.T_camera_hand.rotation[:, 2]

    def T_world_hand(self, T_world_camera: Pose) -> Pose:
        """The hand frame in the world, given the camera's pose there."""
        return T_world_camera.compose(self.T_camera_hand)


@dataclass(frozen=True, kw_only=True)
class OrientedBox:
    """A box in the named frame: centre, axes (the columns of `R_frame_box`) and full side lengths.

    `extent_m[i]` is the side length along column i of `R_frame_box`; extents are not sorted, the
    producer documents its axis order (perception/box.py: in-plane major, in-plane minor, normal).
    """

    center_m: NDArray[np.float64]  # (3,) in `frame`
    R_frame_box: NDArray[np.float64]  # 3 x 3 rotation, columns = box axes in `frame`
    extent_m: NDArray[np.float64]  # (3,) full side lengths (not half), >= 0
    frame: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", _array("center_m", self.center_m, (3,)))
        object.__setattr__(self, "R_frame_box", _rotation("R_frame_box", self.R_frame_box))
        object.__setattr__(self, "extent_m", _array("extent_m", self.extent_m, (3,)))
        object.__setattr__(self, "frame", _frame_name(self.frame))
        if np.any(self.extent_m < 0):
            raise ObservationError(f"extent_m must be >= 0, got {self.extent_m}")

    @property
    def volume_m3(self) -> float:
        return float(np.prod(self.extent_m))

    @property
    def pose(self) -> Pose:
        """The box frame in `frame` as a Pose."""
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.R_frame_box, self.center_m
        return Pose.from_matrix(T)

    def corners_m(self) -> NDArray[np.float64]:
        """8 x 3 corners in `frame`."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        return self.center_m + (signs * self.extent_m / 2) @ self.R_frame_box.T

    def contains(self, points_m: NDArray[np.float64], margin_m: float = 0.0) -> NDArray[np.bool_]:
        """Which of N x 3 points (in `frame`) lie inside the box grown by `margin_m` on every side."""
        local = (np.atleast_2d(points_m) - self.center_m) @ self.R_frame_box
        inside: NDArray[np.bool_] = np.all(np.abs(local) <= self.extent_m / 2 + margin_m, axis=1)
        return inside

    def transformed(self, T_target_frame: Pose, target_frame: str) -> OrientedBox:
        """The same box expressed in `target_frame`; `T_target_frame` maps this box's frame there
        (`box.transformed(frame.T_world_camera, "world")`)."""
        R, t = T_target_frame.rotation, np.asarray(T_target_frame.position_m)
        return OrientedBox(center_m=R @ self.center_m + t, R_frame_box=R @ self.R_frame_box,
                           extent_m=self.extent_m, frame=target_frame)


__all__ = ["FINGERTIPS", "HandObservation", "NUM_HAND_KEYPOINTS", "OrientedBox", "PointCloud"]
