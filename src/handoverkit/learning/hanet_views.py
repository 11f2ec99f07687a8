"""One HANet sample per view: render (or re-project), label every object pixel per theta from the
geometry (`hanet_labels`), mirror for a left hand.

Labels are evaluated on a grid of candidate pixels (every `stride`-th pixel of the object, at
the stored size) and given to the other object pixels from their nearest candidate; pixels of
the hand, the table and the background are 0, pixels no re-projected point reached are 255.
"""
from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import distance_transform_edt

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.learning.hanet_labels import THETAS_DEG, grasp_labels
from handoverkit.learning.hanet_render import View, Viewer, backproject, camera_pose, reproject, scaled_model
from handoverkit.learning.hanet_sites import SiteSpec, _Scene, camera_ok, view_direction

IGNORE = 255
MIRROR_THETAS = [THETAS_DEG.index(-t if t not in (0.0, 90.0) else t) for t in THETAS_DEG]  # 45 <-> -45
MIN_OBJECT_FRACTION = 0.004  # views showing less of the object are drawn again
MAX_CANDIDATES = 300  # per object and image: the grid is coarsened for objects that fill the view


def label_image(points: NDArray, valid: NDArray[np.bool_], geom: NDArray, T: NDArray, scene: _Scene,
                stride: int) -> NDArray[np.uint8]:
    """4 x H x W labels from world points per pixel (H x W x 3) where `valid`."""
    h, w = geom.shape
    out = np.zeros((len(THETAS_DEG), h, w), np.uint8)
    for geoms, cloud, obstacles, _ in scene.targets:
        mask = np.isin(geom, sorted(geoms)) & valid
        if not mask.any():
            continue
        step = max(stride, int(np.ceil(np.sqrt(mask.sum() / MAX_CANDIDATES))))
        grid = np.zeros((h, w), bool)
        grid[step // 2::step, step // 2::step] = True
        cand = mask & grid
        if cand.sum() < 8:
            cand = mask
        px = np.argwhere(cand)
        p = points[px[:, 0], px[:, 1]]
        rays = p - T[:3, 3]
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        good = grasp_labels(p, rays, T[:3, :3], cloud, obstacles)
        index = np.full((h, w), -1)
        index[px[:, 0], px[:, 1]] = np.arange(len(px))
        _, (iy, ix) = distance_transform_edt(~cand, return_indices=True)
        out[:, mask] = good[index[iy[mask], ix[mask]]].T
    return out


def _subsample(view: View, k: int, size: tuple[int, int]) -> View:
    """A view rendered k times larger, sampled at every k-th pixel (exact pinhole intrinsics)."""
    if k == 1:
        return view
    w, h = size
    o = k // 2
    i = view.intrinsics
    intr = CameraIntrinsics(width_px=w, height_px=h, fx_px=i.fx_px / k, fy_px=i.fy_px / k, cx_px=(i.cx_px - o) / k,
                            cy_px=(i.cy_px - o) / k)
    s = (slice(o, o + k * h, k), slice(o, o + k * w, k))
    rgb = np.asarray(cv2.resize(view.rgb, (w, h), interpolation=cv2.INTER_AREA), np.uint8)
    return View(rgb=rgb, depth_ideal_m=view.depth_ideal_m[s],
                depth_m=view.depth_m[s], geom=view.geom[s], intrinsics=intr, T_world_camera=view.T_world_camera)


def _occlusion(viewer: Viewer, scene: _Scene, view: View) -> float:
    """The share of the object's pixels the giver's hand hides (0 without a giver)."""
    if not scene.giver_geoms:
        return 0.0
    obj = sorted(g for t in scene.targets for g in t[0])
    seen = int(np.isin(view.geom, obj).sum())
    alpha = viewer.model.geom_rgba[scene.giver_geoms, 3].copy()
    viewer.model.geom_rgba[scene.giver_geoms, 3] = 0.0
    try:
        full = int(np.isin(viewer.segmentation(view.T_world_camera, view.intrinsics), obj).sum())
    finally:
        viewer.model.geom_rgba[scene.giver_geoms, 3] = alpha
    return 0.0 if full == 0 else 1.0 - seen / full


def _sample(view: View, labels: NDArray, mirror: bool, **extra: Any) -> dict[str, Any]:
    i = view.intrinsics
    rgb, depth = view.rgb, view.depth_m
    cx = i.cx_px
    if mirror:
        rgb, depth, labels = rgb[:, ::-1], depth[:, ::-1], labels[MIRROR_THETAS][:, :, ::-1]
        cx = i.width_px - 1 - i.cx_px
    return {"rgb": np.ascontiguousarray(rgb), "depth_m": np.ascontiguousarray(depth).astype(np.float16),
            "labels": np.ascontiguousarray(labels), "intrinsics": np.array([i.fx_px, i.fy_px, cx, i.cy_px], np.float32),
            "left_hand": np.uint8(mirror), **extra}


def camera_view(spec: SiteSpec, scene: _Scene, viewer: Viewer, rng: np.random.Generator, size: tuple[int, int],
                index: int, stride: int) -> dict[str, Any] | None:
    """One image of a handover or table scene by a camera drawn for the site (None: no good view)."""
    w, h = size
    k = max(1, -(-64 // w))
    camera = scaled_model(spec.camera_model, w * k)
    roll = spec.camera_rolls_deg[index % len(spec.camera_rolls_deg)]
    cell = index // len(spec.camera_rolls_deg)
    heavy = spec.occlusion_bins and cell % 2 == 1
    fixed = spec.ranges_m[(cell // (2 if spec.occlusion_bins else 1)) % len(spec.ranges_m)] if spec.ranges_m else None
    best = None
    for attempt in range(12):
        dist = fixed + rng.uniform(-0.01, 0.01) if fixed is not None else rng.uniform(*spec.range_m)
        pos = scene.centre_m + dist * view_direction(spec, scene, rng, toward_hand=heavy and attempt % 3 != 2)
        if not camera_ok(scene, pos):
            continue
        T = camera_pose(pos, scene.centre_m + rng.uniform(-0.015, 0.015, 3), roll + rng.uniform(-1, 1) * spec.roll_jitter_deg)
        view = _subsample(viewer.render(T, camera, rng, scene.dark), k, size)
        obj = np.isin(view.geom, sorted(g for t in scene.targets for g in t[0]))
        if obj.mean() < MIN_OBJECT_FRACTION:
            continue
        occ = _occlusion(viewer, scene, view) if scene.giver_geoms else 0.0
        best = (view, occ, dist)
        if not spec.occlusion_bins or (occ > 0.4) == heavy:
            break
    if best is None:
        return None
    view, occ, dist = best
    world, _ = backproject(view.depth_ideal_m, view.intrinsics, view.T_world_camera, np.argwhere(np.ones((h, w), bool)))
    labels = label_image(world.reshape(h, w, 3), view.depth_ideal_m > 0, view.geom, view.T_world_camera, scene, stride)
    mirror = bool(rng.uniform() < spec.left_hand_prob)
    return _sample(view, labels, mirror, occlusion=np.float32(occ), roll_deg=np.float32(roll), range_m=np.float32(dist))


def multiview_view(spec: SiteSpec, scene: _Scene, viewer: Viewer, rng: np.random.Generator, size: tuple[int, int],
                   index: int, stride: int) -> dict[str, Any] | None:
    """Two scene cameras 90 degrees apart about the object (the seed's cameras 1 and 3), their
    fused clouds re-projected into a virtual camera at psi between them (22.5 or 67.5 degrees
    half the time, as the seed's synthesised views, else anywhere in 0-90)."""
    w, h = size
    c = scene.centre_m
    r0 = -np.array([c[0], c[1], 0.0]) / np.linalg.norm(c[:2])
    side = np.array([-r0[1], r0[0], 0.0])
    base = np.radians(-45.0 + rng.uniform(-10, 10))

    def direction(az: float, el_deg: float) -> NDArray:
        el = np.radians(el_deg)
        return np.cos(el) * (np.cos(az) * r0 + np.sin(az) * side) + np.array([0.0, 0.0, np.sin(el)])

    source = scaled_model("realsense-d435", max(128, 2 * w))
    views = []
    for psi in (0.0, np.pi / 2):
        for _ in range(6):
            pos = c + rng.uniform(0.55, 0.85) * direction(base + psi, rng.uniform(15, 45))
            if camera_ok(scene, pos):
                views.append(viewer.render(camera_pose(pos, c + rng.uniform(-0.02, 0.02, 3)), source, rng, scene.dark))
                break
    if len(views) < 2:
        return None
    psi_v = np.radians(rng.choice([22.5, 67.5]) if rng.uniform() < 0.5 else rng.uniform(0, 90))
    intr = scaled_model(spec.camera_model, w).intrinsics
    if intr.height_px != h:
        raise ValueError(f"camera model {spec.camera_model} does not make {w}x{h} images")
    for _ in range(8):
        dist = rng.uniform(*spec.range_m)
        pos = c + dist * direction(base + psi_v, rng.uniform(*spec.elevation_deg))
        if camera_ok(scene, pos):
            break
    T = camera_pose(pos, c + rng.uniform(-0.015, 0.015, 3), rng.uniform(-10, 10))
    rgb, depth, geom, world = reproject(views, intr, T)
    obj = np.isin(geom, sorted(g for t in scene.targets for g in t[0]))
    if obj.mean() < MIN_OBJECT_FRACTION:
        return None
    view = View(rgb=rgb, depth_ideal_m=depth, depth_m=depth, geom=geom, intrinsics=intr, T_world_camera=T)
    labels = label_image(world, geom >= 0, geom, T, scene, stride)
    labels[:, geom == -2] = IGNORE
    mirror = bool(rng.uniform() < spec.left_hand_prob)
    return _sample(view, labels, mirror, occlusion=np.float32(-1), roll_deg=np.float32(0), range_m=np.float32(dist))


__all__ = ["IGNORE", "MIRROR_THETAS", "camera_view", "label_image", "multiview_view"]
