"""Camera intrinsics and RGB-D frames, the data every sensor source produces."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from handoverkit.core.errors import SensorError
from handoverkit.core.geometry import Pose


@dataclass(frozen=True, kw_only=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels for an image of width x height (OpenCV convention: x right, y down)."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float

    def __post_init__(self) -> None:
        if self.width_px <= 0 or self.height_px <= 0:
            raise SensorError(f"image size must be positive, got {self.width_px}x{self.height_px}")
        if not (self.fx_px > 0 and self.fy_px > 0):
            raise SensorError(f"focal lengths must be positive, got fx={self.fx_px}, fy={self.fy_px}")
        if not (0 <= self.cx_px <= self.width_px and 0 <= self.cy_px <= self.height_px):
            raise SensorError(
                f"principal point ({self.cx_px}, {self.cy_px}) lies outside the "
                f"{self.width_px}x{self.height_px} image")

    @property
    def fovy_deg(self) -> float:
        return float(np.degrees(2 * np.arctan(self.height_px / (2 * self.fy_px))))

    @property
    def matrix(self) -> NDArray[np.float64]:
        return np.array([[self.fx_px, 0, self.cx_px], [0, self.fy_px, self.cy_px], [0, 0, 1.0]])

    def project(self, points_camera_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Project N x 3 points in the optical frame (z forward) to N x 2 pixel coordinates."""
        p = np.atleast_2d(points_camera_m)
        z = np.where(p[:, 2] > 1e-9, p[:, 2], np.nan)
        return np.stack([self.fx_px * p[:, 0] / z + self.cx_px, self.fy_px * p[:, 1] / z + self.cy_px], axis=1)


@dataclass(frozen=True, kw_only=True)
class RGBDFrame:
    """One RGB-D frame. `T_world_camera` is the optical frame (z forward, x right, y down) in the world."""

    rgb: NDArray[np.uint8]  # H x W x 3, RGB order
    depth_m: NDArray[np.float32]  # H x W, metres along the optical axis; 0 where the sensor has no reading
    intrinsics: CameraIntrinsics
    T_world_camera: Pose
    timestamp_s: float = 0.0
    camera_name: str = "camera"
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        h, w = self.intrinsics.height_px, self.intrinsics.width_px
        if self.rgb.shape != (h, w, 3) or self.rgb.dtype != np.uint8:
            raise SensorError(f"rgb must be a {h}x{w}x3 uint8 image, got {self.rgb.shape} {self.rgb.dtype}")
        if self.depth_m.shape != (h, w):
            raise SensorError(f"depth must be {h}x{w}, got {self.depth_m.shape}")


def points_in_camera(T_world_camera: Pose, points_world_m: ArrayLike) -> NDArray[np.float64]:
    """World points (N x 3, or one point of 3) expressed in the camera's optical frame: N x 3.

    The inverse of `T_world_camera.transform_points`: `T_world_camera.inverse().transform_points(p)`,
    computed as (p - t) R with the pose's own rotation and position, so no matrix is inverted."""
    p = np.atleast_2d(np.asarray(points_world_m, dtype=float))
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must be N x 3 or 3 values, got shape {np.shape(points_world_m)}")
    out: NDArray[np.float64] = (p - np.asarray(T_world_camera.position_m)) @ T_world_camera.rotation
    return out


def project_world_points(intrinsics: CameraIntrinsics, T_world_camera: Pose,
                         points_world_m: ArrayLike) -> NDArray[np.float64]:
    """Pixel coordinates (N x 2, u right, v down) of world points seen by a camera at `T_world_camera`
    (optical frame); NaN for points at or behind the camera plane."""
    return intrinsics.project(points_in_camera(T_world_camera, points_world_m))
