"""What the Fed-HANet pipelines perceive besides HANet's maps (views.py): where the offer is in the
scene cameras' fused cloud (MV), the cloud of one wrist frame (FPP), and the virtual views' camera.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import PerceptionError
from handoverkit.pipelines.fed_hanet.views import fuse_frames


@dataclass(frozen=True, kw_only=True)
class OfferedCloud:
    """The fused cloud around the offer (world), and the offer's rough position."""

    points_m: NDArray[np.float64]  # N x 3
    colors: NDArray[np.uint8]  # N x 3 RGB
    object_m: NDArray[np.float64]  # (3,) the median of what is near the search point


def offered_cloud(frames: Sequence[RGBDFrame], base_m: NDArray[np.float64], search_point_m: NDArray[np.float64],
                  clip_m: float) -> OfferedCloud:
    """The calibrated cameras' frames fused, the offer found within 0.3 m of the search point (robot
    base frame) and 5 cm over the base, and everything farther from it than half the seed's depth
    clip (the background) left out. PerceptionError: fewer than 50 points near the search point."""
    pts, cols = fuse_frames(frames)
    search = base_m + np.asarray(search_point_m)
    near = (np.linalg.norm(pts - search, axis=1) < 0.3) & (pts[:, 2] > base_m[2] + 0.05)
    if int(near.sum()) < 50:
        raise PerceptionError(f"only {int(near.sum())} points within 0.3 m of the search point {search.round(2).tolist()}")
    obj = np.median(pts[near], axis=0)
    keep = np.linalg.norm(pts - obj, axis=1) < clip_m / 2  # the rest is background beyond the clip
    return OfferedCloud(points_m=pts[keep], colors=cols[keep], object_m=obj)


def frame_points(frame: RGBDFrame, clip_m: float) -> NDArray[np.float64]:
    """One frame's points nearer than the depth clip (world)."""
    return fuse_frames([frame], max_range_m=clip_m)[0]


def virtual_intrinsics(width_px: int) -> CameraIntrinsics:
    """The virtual views' camera: the D435's colour focal length scaled to `width_px`, 4:3."""
    w = width_px
    h = round(w * 0.75)
    f = 615.0 * w / 640
    return CameraIntrinsics(width_px=w, height_px=h, fx_px=f, fy_px=f, cx_px=(w - 1) / 2, cy_px=(h - 1) / 2)


__all__ = ["OfferedCloud", "frame_points", "offered_cloud", "virtual_intrinsics"]
