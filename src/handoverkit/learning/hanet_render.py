"""Rendering for the HANet data set: one movable camera per scene, RGB-D and geom segmentation at
any pose, and the multi-view re-projection of two cameras' fused point clouds.

A scene carries a single MuJoCo camera whose pose is written into `data.cam_xpos/cam_xmat` before
each render (MuJoCo's visualiser reads the pose from there), so views, rolls and ranges change
without recompiling. Depth is rendered ideal (for the labels) and then given the camera model's
noise (what is stored).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.sim.camera_models import CAMERA_MODELS, CameraModel
from handoverkit.sim.depth_noise import apply_depth_noise
from handoverkit.sim.rendering import sized_renderer

CAMERA_NAME = "cam_hanet"
_R_CAM_OPTICAL = np.diag([1.0, -1.0, -1.0])  # MuJoCo cameras look along -z with y up


def camera_pose(position_m: NDArray, look_at_m: NDArray, roll_deg: float = 0.0) -> NDArray[np.float64]:
    """T_world_camera (4 x 4, optical frame: z forward, x right, y down) looking from position at
    look_at with the world's z up in the image, then turned by roll_deg about the optical axis."""
    z = np.asarray(look_at_m, float) - np.asarray(position_m, float)
    z /= np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.97 else np.array([1.0, 0.0, 0.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    r = np.radians(roll_deg)
    x, y = np.cos(r) * x + np.sin(r) * y, -np.sin(r) * x + np.cos(r) * y
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.column_stack([x, y, z]), position_m
    return T


@dataclass(frozen=True, kw_only=True)
class View:
    """One rendered view: ideal and noisy depth (metres, 0 = no reading), geom ids (-1 = none)."""

    rgb: NDArray[np.uint8]
    depth_ideal_m: NDArray[np.float32]
    depth_m: NDArray[np.float32]
    geom: NDArray[np.int32]
    intrinsics: CameraIntrinsics
    T_world_camera: NDArray[np.float64]


def scaled_model(name: str, width_px: int) -> CameraModel:
    return CAMERA_MODELS.get(name).scaled(width_px)


class Viewer:
    """Renders a compiled model's `cam_hanet` camera at arbitrary poses."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.cam = model.camera(CAMERA_NAME).id
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}

    def _renderer(self, w: int, h: int) -> mujoco.Renderer:
        if (w, h) not in self._renderers:
            self._renderers[(w, h)] = sized_renderer(self.model, w, h)
        return self._renderers[(w, h)]

    def _place(self, T: NDArray, intr: CameraIntrinsics) -> mujoco.Renderer:
        self.data.cam_xpos[self.cam] = T[:3, 3]
        self.data.cam_xmat[self.cam] = (T[:3, :3] @ _R_CAM_OPTICAL).reshape(-1)
        self.model.cam_fovy[self.cam] = intr.fovy_deg
        return self._renderer(intr.width_px, intr.height_px)

    def segmentation(self, T: NDArray, intr: CameraIntrinsics) -> NDArray[np.int32]:
        r = self._place(T, intr)
        r.enable_segmentation_rendering()
        r.update_scene(self.data, camera=self.cam)
        raw = r.render()
        r.disable_segmentation_rendering()
        return np.where(raw[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), raw[..., 0], -1).astype(np.int32)

    def render(self, T: NDArray, camera: CameraModel, rng: np.random.Generator, dark_geoms=()) -> View:
        intr = camera.intrinsics
        r = self._place(T, intr)
        r.update_scene(self.data, camera=self.cam)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(self.data, camera=self.cam)
        depth = r.render().astype(np.float32)
        r.disable_depth_rendering()
        geom = self.segmentation(T, intr)
        depth[depth > 2 * camera.depth_max_m] = 0.0  # the far plane is no reading
        dark = np.isin(geom, list(dark_geoms)) if len(dark_geoms) else None
        noisy = apply_depth_noise(depth, camera.noise, rng, dark_or_shiny_mask=dark,
                                  depth_min_m=camera.depth_min_m, depth_max_m=camera.depth_max_m)
        return View(rgb=rgb, depth_ideal_m=depth, depth_m=noisy.astype(np.float32), geom=geom, intrinsics=intr,
                    T_world_camera=T)

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()


def backproject(depth_m: NDArray, intr: CameraIntrinsics, T: NDArray, pixels: NDArray | None = None
                ) -> tuple[NDArray, NDArray]:
    """World points and unit rays from the camera (both N x 3) of the pixels (N x 2 as (v, u);
    default: every pixel with a reading)."""
    if pixels is None:
        pixels = np.argwhere(depth_m > 0)
    v, u = pixels[:, 0].astype(float), pixels[:, 1].astype(float)
    z = depth_m[pixels[:, 0], pixels[:, 1]].astype(float)
    cam = np.stack([(u - intr.cx_px) * z / intr.fx_px, (v - intr.cy_px) * z / intr.fy_px, z], 1)
    world = cam @ T[:3, :3].T + T[:3, 3]
    rays = world - T[:3, 3]
    return world, rays / np.maximum(np.linalg.norm(rays, axis=1, keepdims=True), 1e-9)


def reproject(views: list[View], intr: CameraIntrinsics, T: NDArray
              ) -> tuple[NDArray[np.uint8], NDArray[np.float32], NDArray[np.int32], NDArray[np.float64]]:
    """The views' fused clouds (noisy depth, where the sensors read) seen from a virtual pinhole
    camera: (rgb, depth, geom id, ideal world point H x W x 3) with a z-buffer per pixel; pixels
    no point lands on are null: black, depth 0, geom -2."""
    h, w = intr.height_px, intr.width_px
    pts: list[NDArray] = []
    cols: list[NDArray] = []
    gids: list[NDArray] = []
    ideal: list[NDArray] = []
    for view in views:
        px = np.argwhere(view.depth_m > 0)
        p, _ = backproject(view.depth_m, view.intrinsics, view.T_world_camera, px)
        good = view.depth_ideal_m[px[:, 0], px[:, 1]] > 0
        pi, _ = backproject(view.depth_ideal_m, view.intrinsics, view.T_world_camera, px[good])
        pts.append(p[good])
        ideal.append(pi)
        cols.append(view.rgb[px[good, 0], px[good, 1]])
        gids.append(view.geom[px[good, 0], px[good, 1]])
    P, C, G, W = np.vstack(pts), np.vstack(cols), np.concatenate(gids), np.vstack(ideal)
    cam = (P - T[:3, 3]) @ T[:3, :3]
    front = cam[:, 2] > 0.02
    cam, C, G, W = cam[front], C[front], G[front], W[front]
    u = np.round(intr.fx_px * cam[:, 0] / cam[:, 2] + intr.cx_px).astype(int)
    v = np.round(intr.fy_px * cam[:, 1] / cam[:, 2] + intr.cy_px).astype(int)
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    u, v, z, C, G, W = u[inside], v[inside], cam[inside, 2], C[inside], G[inside], W[inside]
    flat = v * w + u
    order = np.lexsort((z, flat))  # nearest first within each pixel
    flat_sorted = flat[order]
    first = order[np.r_[True, flat_sorted[1:] != flat_sorted[:-1]]]
    rgb = np.zeros((h * w, 3), np.uint8)
    depth = np.zeros(h * w, np.float32)
    geom = np.full(h * w, -2, np.int32)
    world = np.zeros((h * w, 3))
    rgb[flat[first]], depth[flat[first]], geom[flat[first]], world[flat[first]] = C[first], z[first], G[first], W[first]
    return rgb.reshape(h, w, 3), depth.reshape(h, w), geom.reshape(h, w), world.reshape(h, w, 3)


# Surfaces per site style: (base colours to draw from, pattern contrast, stripe probability).
_STYLES = {
    "office": (((0.55, 0.42, 0.30), (0.45, 0.45, 0.47), (0.75, 0.72, 0.65), (0.30, 0.30, 0.33), (0.62, 0.55, 0.45)), 0.10, 0.3),
    "bed": (((0.92, 0.93, 0.95), (0.80, 0.88, 0.95), (0.85, 0.93, 0.88), (0.95, 0.92, 0.85)), 0.05, 0.6),
    "lab": (((0.20, 0.20, 0.22), (0.35, 0.36, 0.40), (0.50, 0.50, 0.50)), 0.05, 0.1),
    "table": (((0.58, 0.44, 0.30), (0.70, 0.70, 0.68), (0.40, 0.30, 0.22), (0.85, 0.85, 0.82)), 0.12, 0.2),
    "bin": (((0.15, 0.25, 0.45), (0.25, 0.25, 0.27), (0.55, 0.35, 0.20)), 0.05, 0.0),
}
STYLES = tuple(_STYLES)


def paint_surfaces(model: mujoco.MjModel, style: str, rng: np.random.Generator) -> None:
    """Repaint the floor, table (or bed) and sky textures in a site style's colours (call before a
    renderer is made: renderers upload textures when created)."""
    bases, contrast, stripes = _STYLES[style]
    for t in range(model.ntex):
        name = model.texture(t).name
        if name not in ("floor", "table", "sky"):
            continue
        w, h, c = int(model.tex_width[t]), int(model.tex_height[t]), int(model.tex_nchannel[t])
        base = np.array(bases[rng.integers(len(bases))]) * rng.uniform(0.85, 1.1)
        if name == "sky":  # walls: lighter and plainer than the surfaces
            base = 0.6 * base + 0.4 * rng.uniform(0.6, 0.95)
        y, x = np.mgrid[0:h, 0:w]
        pattern = np.zeros((h, w))
        if rng.uniform() < stripes:
            pattern = 0.5 + 0.5 * np.sign(np.sin(2 * np.pi * x / rng.uniform(8, 40)))
        img = base + contrast * (pattern[..., None] - 0.5) + rng.normal(0, 0.02, (h, w, 3))
        img = (np.clip(img, 0, 1) * 255).astype(np.uint8)
        if c == 4:
            img = np.concatenate([img, np.full((h, w, 1), 255, np.uint8)], axis=2)
        if c in (3, 4):
            a = int(model.tex_adr[t])
            model.tex_data[a:a + w * h * c] = img.reshape(-1)


__all__ = ["CAMERA_NAME", "STYLES", "View", "Viewer", "backproject", "camera_pose", "paint_surfaces", "reproject",
           "scaled_model"]
