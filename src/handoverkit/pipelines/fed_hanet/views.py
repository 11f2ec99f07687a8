"""Geometry and inference helpers of the Fed-HANet pipelines (seed 001, Sec. III-B and IV):
approach directions psi, camera poses that look at the object from them, point-cloud fusion and
re-projection to virtual views (MV), the 6-DoF grasp of a pixel, the jaw width a grasp would need
(the narrow-side check), the missing-depth test, and HANet inference.

numpy only at import; `predict_view` imports learning/hanet/predict.py (torch) when it runs.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame, points_in_camera
from handoverkit.core.geometry import Pose, matrix_to_quat

__all__ = ["ViewCandidate", "approach_direction", "camera_pose_looking_at", "depth_at", "foreground_center",
           "fuse_frames", "grasp_from_pixel", "jaw_width_m", "predict_view", "render_view", "view_pose"]

_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, kw_only=True)
class ViewCandidate:
    """One affordance peak of one view: where, how the jaws turn, and how good."""

    pixel: tuple[int, int]  # (u right, v down) in the view's image
    theta_deg: float  # jaw closing direction in the image, counter-clockwise from +u
    score: float  # graspable probability
    psi_deg: float | None = None  # approach direction of the view it came from


def approach_direction(psi_deg: float, toward_user: NDArray[np.float64]) -> NDArray[np.float64]:
    """Horizontal unit approach direction: psi 90 faces the user (along `toward_user`, the robot
    base to the object), psi 0 is perpendicular to the user (from the robot's right side)."""
    u = np.array([toward_user[0], toward_user[1], 0.0])
    u /= max(float(np.linalg.norm(u)), 1e-9)
    side = np.cross(_Z, u)
    psi = np.radians(psi_deg)
    out: NDArray[np.float64] = np.sin(psi) * u + np.cos(psi) * side
    return out


def camera_pose_looking_at(position_m: NDArray[np.float64], target_m: NDArray[np.float64]) -> Pose:
    """An optical frame (z forward, x right, y down) at `position_m` looking at `target_m`, image
    rows going down in the vertical plane through the line of sight."""
    z = np.asarray(target_m, float) - np.asarray(position_m, float)
    z /= np.linalg.norm(z)
    x = np.cross(-_Z, z)
    if np.linalg.norm(x) < 1e-6:  # straight down: any roll will do
        x = np.array([0.0, -1.0, 0.0])
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return Pose(position_m=tuple(position_m), quat_wxyz=tuple(matrix_to_quat(R)))


def view_pose(object_m: NDArray[np.float64], psi_deg: float, toward_user: NDArray[np.float64], *,
              distance_m: float, elevation_deg: float) -> Pose:
    """The camera pose `distance_m` from the object, looking at it along direction psi tilted
    `elevation_deg` downward."""
    a = approach_direction(psi_deg, toward_user)
    el = np.radians(elevation_deg)
    sight = np.cos(el) * a - np.sin(el) * _Z
    return camera_pose_looking_at(np.asarray(object_m) - distance_m * sight, np.asarray(object_m))


def depth_at(depth_m: NDArray[Any], u: int, v: int, window_px: int = 1) -> float | None:
    """The median valid depth within `window_px` of pixel (u, v), or None where the sensor has no
    reading there (reflective or dark material, out of range): the seed's missing-depth case."""
    h, w = depth_m.shape
    patch = depth_m[max(0, v - window_px):min(h, v + window_px + 1), max(0, u - window_px):min(w, u + window_px + 1)]
    valid = patch[np.isfinite(patch) & (patch > 0)]
    return float(np.median(valid)) if valid.size else None


def grasp_from_pixel(T_world_camera: Pose, intrinsics: CameraIntrinsics, pixel: tuple[int, int], depth_m: float,
                     theta_deg: float, *, grasp_depth_m: float) -> tuple[Pose, NDArray[np.float64]]:
    """The 6-DoF tool pose of an affordance pixel and the surface point it was seen at (world).

    Tool z (the approach) runs along the camera ray through the pixel, tool y (the closing axis)
    along the image direction theta; the tool centre point sits `grasp_depth_m` past the surface."""
    k = intrinsics
    u, v = pixel
    ray = np.array([(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0])
    surface = ray * depth_m
    z = ray / np.linalg.norm(ray)
    th = np.radians(theta_deg)
    d = np.array([np.cos(th), -np.sin(th), 0.0])  # image rows grow downward
    y = d - (d @ z) * z
    y /= np.linalg.norm(y)
    R_cam = np.column_stack([np.cross(y, z), y, z])
    R = T_world_camera.rotation @ R_cam
    surface_w = T_world_camera.transform_points(surface)
    tcp = surface_w + grasp_depth_m * R[:, 2]
    return Pose(position_m=tuple(tcp), quat_wxyz=tuple(matrix_to_quat(R))), surface_w


def jaw_width_m(points_m: NDArray[np.float64], grasp: Pose, *, reach_m: float, finger_half_width_m: float = 0.01,
                slab_m: float = 0.03, gap_m: float = 0.006) -> float | None:
    """How wide the jaws must open at `grasp`: the extent along the closing axis of the surface
    run, without gaps over `gap_m`, through the grasp line, among the points in the fingers' slab.
    None: no point there. A run that reaches `reach_m` from the centre is reported as that wide."""
    local = (np.asarray(points_m) - np.asarray(grasp.position_m)) @ grasp.rotation
    keep = (np.abs(local[:, 0]) < finger_half_width_m) & (np.abs(local[:, 2]) < slab_m) & (np.abs(local[:, 1]) < reach_m)
    y = np.sort(local[keep, 1])
    if y.size == 0:
        return None
    i = int(np.argmin(np.abs(y)))
    gaps = np.diff(y) > gap_m
    lo = i - int(np.argmax(gaps[:i][::-1])) if i > 0 and gaps[:i].any() else 0
    hi = i + int(np.argmax(gaps[i:])) if gaps[i:].any() else y.size - 1
    return float(y[hi] - y[lo])


def _points(frame: RGBDFrame, max_range_m: float) -> tuple[NDArray[np.float64], NDArray[np.uint8]]:
    d = frame.depth_m
    v, u = np.nonzero(np.isfinite(d) & (d > 0) & (d < max_range_m))
    k = frame.intrinsics
    z = d[v, u].astype(float)
    cam = np.stack([(u - k.cx_px) * z / k.fx_px, (v - k.cy_px) * z / k.fy_px, z], axis=-1)
    return frame.T_world_camera.transform_points(cam), frame.rgb[v, u]


def foreground_center(frame: RGBDFrame, *, table_z_m: float, clip_m: float, min_points: int = 50) -> NDArray[np.float64] | None:
    """Where the offered object is, roughly: the median of what is nearer than the seed's depth
    clip and above the table (the giver's hand and the object). None when too little is there."""
    pts, _ = _points(frame, clip_m)
    pts = pts[pts[:, 2] > table_z_m + 0.05]
    return np.median(pts, axis=0) if len(pts) >= min_points else None


def fuse_frames(frames: Sequence[RGBDFrame], *, max_range_m: float = 2.5) -> tuple[NDArray[np.float64], NDArray[np.uint8]]:
    """The calibrated cameras' frames as one coloured cloud in the common frame (N x 3, N x 3 RGB)."""
    parts = [_points(f, max_range_m) for f in frames]
    return np.concatenate([p for p, _ in parts]), np.concatenate([c for _, c in parts])


def render_view(points_m: NDArray[np.float64], colors: NDArray[np.uint8], T_world_camera: Pose,
                intrinsics: CameraIntrinsics, *, splat_px: int = 2) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
    """A virtual RGB-D image of the fused cloud from a camera that is not there (the seed's
    re-projection): the nearest point per pixel, each point splatted over `splat_px` squared
    pixels; pixels that no point reaches stay black with depth 0 (the seed's null values)."""
    k = intrinsics
    h, w = k.height_px, k.width_px
    cam = points_in_camera(T_world_camera, points_m)
    front = cam[:, 2] > 0.05
    cam, col = cam[front], colors[front]
    u0 = np.floor(cam[:, 0] / cam[:, 2] * k.fx_px + k.cx_px).astype(np.int64)
    v0 = np.floor(cam[:, 1] / cam[:, 2] * k.fy_px + k.cy_px).astype(np.int64)
    offs = [(du, dv) for du in range(splat_px) for dv in range(splat_px)]
    u = np.concatenate([u0 + du for du, _ in offs])
    v = np.concatenate([v0 + dv for _, dv in offs])
    z = np.tile(cam[:, 2], len(offs))
    c = np.tile(col, (len(offs), 1))
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    u, v, z, c = u[inside], v[inside], z[inside], c[inside]
    flat = v * w + u
    order = np.lexsort((z, flat))  # by pixel, nearest first
    _, first = np.unique(flat[order], return_index=True)
    pick = order[first]
    rgb = np.zeros((h, w, 3), np.uint8)
    depth = np.zeros((h, w), np.float32)
    rgb[v[pick], u[pick]] = c[pick]
    depth[v[pick], u[pick]] = z[pick]
    return rgb, depth


def predict_view(model: Any, rgb: NDArray[np.uint8], depth_m: NDArray[Any], intrinsics: CameraIntrinsics, *,
                 top_k: int, min_separation_px: int,
                 psi_deg: float | None = None, maps: NDArray[np.float32] | None = None
                 ) -> tuple[list[ViewCandidate], ViewCandidate]:
    """HANet's best pixels of one view that have depth, best first (learning/hanet/predict.py),
    and the highest-scoring pixel of all, depth or not: the seed's target, whose missing depth
    makes FPP move closer. `maps`: the view's graspable maps when already computed."""
    from handoverkit.learning.hanet.predict import graspable_maps, predict_grasps

    k = intrinsics
    if maps is None:
        maps = graspable_maps(model, rgb, np.asarray(depth_m, np.float32))  # T x H x W at the frame's size
    t, v, u = np.unravel_index(int(np.argmax(maps)), maps.shape)
    top = ViewCandidate(pixel=(int(u), int(v)), theta_deg=float(model.config.thetas_deg[int(t)]),
                        score=float(maps[t, v, u]), psi_deg=psi_deg)
    cands = predict_grasps(model, rgb, depth_m, (k.fx_px, k.fy_px, k.cx_px, k.cy_px), top_k=top_k,
                           min_separation_px=min_separation_px, psi_deg=psi_deg, maps=maps)
    return [ViewCandidate(pixel=(int(c.pixel[0]), int(c.pixel[1])), theta_deg=float(c.theta_deg), score=float(c.score),
                          psi_deg=psi_deg) for c in cands], top
