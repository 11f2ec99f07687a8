"""What the Fed-HANet pipelines perceive besides HANet's maps (views.py): where the offer is in the
scene cameras' fused cloud (MV), the cloud of one wrist frame (FPP), the giver's fingers from
MediaPipe's keypoints and the depth, and the virtual views' camera.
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


# MediaPipe's keypoints along each finger, from the wrist to the tip
FINGER_CHAINS = ((0, 1, 2, 3, 4), (0, 5, 6, 7, 8), (0, 9, 10, 11, 12), (0, 13, 14, 15, 16), (0, 17, 18, 19, 20))


def lifted_keypoints(frame: RGBDFrame, kps: NDArray[np.float64], *, window_px: int = 3,
                     hand_depth_m: float = 0.08) -> list[NDArray[np.float64] | None]:
    """One hand's 21 keypoints (pixels) in the world, each lifted by the nearer quarter of the
    valid depth around it (a finger is thin: the window also holds what lies behind it). None for
    a keypoint without depth near it, or lifted more than `hand_depth_m` from the hand's median
    depth (the window held only what lies behind the finger)."""
    k, d = frame.intrinsics, np.asarray(frame.depth_m, float)
    h, w = d.shape
    depths: list[float | None] = []
    for u, v in np.asarray(kps, float):
        iu, iv = int(round(u)), int(round(v))
        win = d[max(iv - window_px, 0):min(iv + window_px + 1, h), max(iu - window_px, 0):min(iu + window_px + 1, w)]
        z = win[np.isfinite(win) & (win > 0)]
        ok = 0 <= iu < w and 0 <= iv < h and z.size > 0
        depths.append(float(np.percentile(z, 25)) if ok else None)
    known = [z for z in depths if z is not None]
    hand_z = float(np.median(known)) if known else 0.0
    lifted: list[NDArray[np.float64] | None] = []
    for (u, v), zc in zip(np.asarray(kps, float), depths):
        if zc is None or abs(zc - hand_z) > hand_depth_m:
            lifted.append(None)
            continue
        cam = np.array([(u - k.cx_px) * zc / k.fx_px, (v - k.cy_px) * zc / k.fy_px, zc])
        lifted.append(frame.T_world_camera.transform_points(cam[None])[0])
    return lifted


def hand_points_m(frame: RGBDFrame, keypoints_px: Sequence[NDArray[np.float64]], *, step_m: float = 0.005,
                  window_px: int = 3, hand_depth_m: float = 0.08) -> NDArray[np.float64]:
    """The giver's fingers in the world: each detected hand's keypoints lifted (`lifted_keypoints`)
    and points every `step_m` along each finger between them; a finger segment with an end not
    lifted is left out."""
    out: list[NDArray[np.float64]] = []
    for kps in keypoints_px:
        lifted = lifted_keypoints(frame, kps, window_px=window_px, hand_depth_m=hand_depth_m)
        for chain in FINGER_CHAINS:
            for a, b in zip(chain, chain[1:]):
                pa, pb = lifted[a], lifted[b]
                if pa is None or pb is None:
                    continue
                n = max(2, int(np.ceil(np.linalg.norm(pb - pa) / step_m)) + 1)
                out.append(pa + np.linspace(0.0, 1.0, n)[:, None] * (pb - pa))
    return np.concatenate(out) if out else np.zeros((0, 3))


def virtual_intrinsics(width_px: int) -> CameraIntrinsics:
    """The virtual views' camera: the D435's colour focal length scaled to `width_px`, 4:3."""
    w = width_px
    h = round(w * 0.75)
    f = 615.0 * w / 640
    return CameraIntrinsics(width_px=w, height_px=h, fx_px=f, fy_px=f, cx_px=(w - 1) / 2, cy_px=(h - 1) / 2)


__all__ = ["FINGER_CHAINS", "OfferedCloud", "frame_points", "hand_points_m", "lifted_keypoints",
           "offered_cloud", "virtual_intrinsics"]
