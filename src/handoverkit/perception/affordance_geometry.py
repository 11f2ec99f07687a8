"""Name a tool's functional part by its shape in depth, after the network has found the parts.

The network trained on renders draws the parts' outlines well on real images but names the heads
of real tools poorly: on real UMD images it calls a turner's flat blade and a hammer's head
"scoop" (docs/real_data.md). Those parts differ in shape more than in looks, which is how UMD's
own detector told them apart ("Affordance detection of tool parts from geometric features"):
a support surface is a plane, a pound head bulges towards the camera, a scoop is dished. So each
connected part the network labels scoop, pound or support is measured in the depth image and
renamed when its shape is decisive:

- convex (its centre stands `convex_rise_m` or more nearer the camera than its rim): pound;
- planar (robust scatter about its plane under `planar_scatter_m` and centre within
  `flat_dish_m` of its rim): support, or cut when it is `blade_aspect` times longer than wide;
- dished (its centre `flat_dish_m` or more farther than its rim): scoop;
- anything else (mixed surfaces, too few depth pixels) keeps the network's name.

The thresholds come from the sensor, not from the images scored: a Kinect-class camera's random
depth error at 0.7 m is about 1 mm (Khoshelham and Oude Elberink, Sensors 2012), so a plane
scatters well under 3 mm and a 2 mm dish is beyond noise. The sensitivity of the real-image
figures to each threshold is in docs/real_data.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError

SCOOP, POUND, SUPPORT, CUT = 3, 5, 6, 2
_RENAMED = (SCOOP, POUND, SUPPORT)


@dataclass(frozen=True, kw_only=True)
class PartGeometryConfig:
    focal_px: float = 525.0  # a Kinect-class camera at 640 x 480; the shape tests barely depend on it
    planar_scatter_m: float = 0.003
    flat_dish_m: float = 0.002
    convex_rise_m: float = 0.004
    blade_aspect: float = 3.0
    min_part_px: int = 40

    def __post_init__(self) -> None:
        for name in ("focal_px", "planar_scatter_m", "flat_dish_m", "convex_rise_m", "blade_aspect"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"PartGeometryConfig.{name} must be a positive number, got {v!r}")
        if not (isinstance(self.min_part_px, int) and self.min_part_px >= 10):
            raise ConfigError(f"PartGeometryConfig.min_part_px must be an integer >= 10, got {self.min_part_px!r}")


DEFAULT_PART_GEOMETRY = PartGeometryConfig()


@dataclass(frozen=True, kw_only=True)
class PartShape:
    scatter_m: float  # robust spread of the part's points about their plane (1.4826 x MAD)
    dish_m: float  # centre minus rim along the plane's normal; > 0 towards the camera (convex)
    aspect: float  # the part's length over its width, in its plane


def _points(mask: NDArray[np.bool_], depth_m: NDArray[np.float32], focal_px: float) -> NDArray[np.float64]:
    h, w = mask.shape
    v, u = np.nonzero(mask)
    z = depth_m[v, u].astype(np.float64)
    return np.column_stack([(u - w / 2) * z / focal_px, (v - h / 2) * z / focal_px, z])


def _plane(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """(centre, normal towards the camera, inliers): least squares refitted on the points within
    four robust sigmas, so that a rim pixel on the table behind does not tilt the plane."""
    keep = np.ones(len(p), bool)
    centre, normal = np.median(p, axis=0), np.array([0.0, 0.0, -1.0])
    for _ in range(3):
        centre = np.median(p[keep], axis=0)
        normal = np.linalg.svd(p[keep] - centre, full_matrices=False)[2][2]
        normal = normal if normal[2] < 0 else -normal
        r = (p - centre) @ normal
        mad = float(np.median(np.abs(r[keep])))
        keep = np.abs(r) < max(4 * 1.4826 * mad, 0.001)
        if keep.sum() < 3:
            keep[:] = True
            break
    return centre, normal, keep


def part_shape(mask: NDArray[np.bool_], depth_m: NDArray[np.float32], focal_px: float) -> PartShape:
    """The shape of one part (its pixels `mask`, all with valid depth) from its depth."""
    import cv2

    p = _points(mask, depth_m, focal_px)
    centre, normal, keep = _plane(p)
    r = (p - centre) @ normal
    inside = cv2.distanceTransform(mask.astype(np.uint8), cv2.DIST_L2, 3)[mask]
    rim_below, centre_above = np.percentile(inside, [30, 70])
    inner, rim = inside >= centre_above, inside <= rim_below
    dish = float(np.median(r[inner]) - np.median(r[rim])) if inner.any() and rim.any() else 0.0
    scatter = float(1.4826 * np.median(np.abs(r - np.median(r))))
    s = np.linalg.svd(p[keep] - p[keep].mean(axis=0), compute_uv=False)
    return PartShape(scatter_m=scatter, dish_m=dish, aspect=float(s[0] / max(s[1], 1e-12)))


def name_by_shape(shape: PartShape, current: int, config: PartGeometryConfig) -> int:
    if shape.dish_m >= config.convex_rise_m:
        return POUND
    if abs(shape.dish_m) < config.flat_dish_m and shape.scatter_m < config.planar_scatter_m:
        return CUT if shape.aspect > config.blade_aspect else SUPPORT
    if shape.dish_m <= -config.flat_dish_m:
        return SCOOP
    return current


def refine_by_geometry(labels: NDArray[np.uint8], depth_m: NDArray, config: PartGeometryConfig = DEFAULT_PART_GEOMETRY
                       ) -> NDArray[np.uint8]:
    """`labels` (H x W UMD ids) with each connected scoop, pound or support part renamed by its
    shape in `depth_m` (H x W metres; 0 or NaN missing). Parts with too few depth pixels keep
    their name."""
    import cv2

    labels = np.asarray(labels)
    depth = np.asarray(depth_m, dtype=np.float32)
    if labels.ndim != 2 or depth.shape != labels.shape:
        raise ConfigError(f"refine_by_geometry needs an H x W label map and depth of the same size, got labels "
                          f"{labels.shape} and depth {depth.shape}")
    valid = np.isfinite(depth) & (depth > 0)
    out = labels.astype(np.uint8, copy=True)
    kernel = np.ones((3, 3), np.uint8)
    for c in _RENAMED:
        n, comp = cv2.connectedComponents((labels == c).astype(np.uint8))
        for k in range(1, n):
            part = comp == k
            # eroded: the outline pixels mix the part's depth with what lies behind it
            measured = cv2.erode((part & valid).astype(np.uint8), kernel).astype(bool)
            if measured.sum() < config.min_part_px:
                continue
            out[part] = name_by_shape(part_shape(measured, depth, config.focal_px), c, config)
    return out


__all__ = ["DEFAULT_PART_GEOMETRY", "PartGeometryConfig", "PartShape", "name_by_shape", "part_shape", "refine_by_geometry"]
