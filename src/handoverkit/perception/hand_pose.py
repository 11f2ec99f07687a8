"""The hand's 3D pose from 2D keypoints and a depth image (the soft-handover seed, 004, III-A1).

Position: the depth at the pixel midway between the middle and ring knuckles (keypoints 9 and
13), deprojected with the intrinsics. Orientation: the plane fitted by least squares (SVD) to the
keypoints that are not fingertips (4, 8, 12, 16, 20 are left out); z is its normal, x and y lie in it.

Robustness added to the seed's recipe, each documented in `HandPoseConfig`:
- a keypoint's depth is the median of the valid depths in a small window around its pixel, so
  single holes and speckle do not matter;
- the plane is fitted by an exhaustive consensus over all keypoint triplets (deterministic, at
  most 560 triplets) before the SVD refit, so keypoints whose depth lands on the held object
  (nearer than the hand) or on the background are rejected as outliers;
- the position's depth must be consistent with the hand plane: window depths farther than
  `object_reject_m` from the plane (an object in front of the knuckles) are ignored, and if none
  remain the position is, optionally, where the pixel's ray meets the plane.

Orientation rule: z points from the hand toward the camera (the side of the hand the camera sees;
for a palm-up hand under an overhead camera, out of the palm); x is the direction from the wrist
(0) to the middle knuckle (9), both taken where their pixel rays meet the plane; y = z x x.
The depth is the visible skin surface, so the position lies on the surface of the palm, not at
the mid-thickness of the hand where MediaPipe's (and the simulator's) skeleton joints sit.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import ConfigError, HandDepthMissingError, NoHandError, TooFewKeypointsError
from handoverkit.core.geometry import Pose
from handoverkit.core.observations import FINGERTIPS, NUM_HAND_KEYPOINTS, HandObservation
from handoverkit.perception.hands_mediapipe import HandDetection
from handoverkit.perception.pointcloud import pixel_rays

PLANE_KEYPOINTS = tuple(i for i in range(NUM_HAND_KEYPOINTS) if i not in FINGERTIPS)
PALM_KEYPOINTS = (0, 1, 2, 5, 9, 13, 17)  # wrist, thumb base, the four knuckles: on the palm in any grasp
WRIST, MIDDLE_MCP, RING_MCP = 0, 9, 13


@dataclass(frozen=True, kw_only=True)
class HandPoseConfig:
    window_radius_px: int = 3  # depth per keypoint: median of valid depths in a (2r+1)^2 window
    plane_inlier_m: float = 0.015  # a keypoint within this of a candidate plane supports it (hand is not flat)
    object_reject_m: float = 0.02  # depths at the hand pixel farther than this from the plane are not the hand
    min_plane_keypoints: int = 4  # fewer valid (or inlier) palm keypoints: TooFewKeypointsError
    plane_fallback: bool = True  # no hand depth at the position pixel: use the ray-plane intersection
    min_score: float = 0.0  # detections scoring below this count as no hand

    def __post_init__(self) -> None:
        if not (isinstance(self.window_radius_px, int) and 0 <= self.window_radius_px <= 20):
            raise ConfigError(f"window_radius_px must be an integer in [0, 20], got {self.window_radius_px!r}")
        for name in ("plane_inlier_m", "object_reject_m"):
            v = getattr(self, name)
            if not 0.0 < v <= 0.2:
                raise ConfigError(f"{name} must be in (0, 0.2] m, got {v!r}")
        if not 3 <= self.min_plane_keypoints <= len(PALM_KEYPOINTS):
            raise ConfigError(f"min_plane_keypoints must be in [3, {len(PALM_KEYPOINTS)}], got {self.min_plane_keypoints!r}")
        if not 0.0 <= self.min_score <= 1.0:
            raise ConfigError(f"min_score must be in [0, 1], got {self.min_score!r}")


def window_depths(depth_m: NDArray, u_px: float, v_px: float, radius_px: int) -> NDArray[np.float64]:
    """The valid (finite, > 0) depths in the window of `radius_px` around pixel (u, v); empty if none."""
    h, w = depth_m.shape
    u, v = int(round(u_px)), int(round(v_px))
    if not (0 <= u < w and 0 <= v < h):
        return np.zeros(0)
    win = np.asarray(depth_m[max(0, v - radius_px):v + radius_px + 1, max(0, u - radius_px):u + radius_px + 1],
                     dtype=float).ravel()
    return win[np.isfinite(win) & (win > 0)]


def fit_plane_svd(points_m: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Least-squares plane through N >= 3 points: (centroid, unit normal, RMS residual)."""
    p = np.asarray(points_m, dtype=float)
    c = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - c, full_matrices=False)
    n = vt[2]
    return c, n, float(np.sqrt(np.mean(((p - c) @ n) ** 2)))


def robust_plane(points_m: NDArray, inlier_m: float, voters_m: NDArray | None = None) -> NDArray[np.bool_]:
    """Inlier mask (over `points_m`) of the plane with the most support among the planes through
    every triplet of `points_m`; `voters_m` support planes with half a vote each but define none. Ties: the smaller
    summed residual. Refined by two SVD refits. Deterministic."""
    p = np.asarray(points_m, dtype=float)
    tri = np.array(list(combinations(range(len(p)), 3)), dtype=int).reshape(-1, 3)
    n = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-6  # collinear triplets (e.g. three joints of one straight finger) define no plane
    if not ok.any():
        return np.zeros(len(p), dtype=bool)
    tri, n = tri[ok], n[ok] / norm[ok, None]
    r = np.abs(np.einsum("mnk,mk->mn", p[None, :, :] - p[tri[:, 0]][:, None, :], n))
    support = (r <= inlier_m).sum(axis=1)
    cost = np.minimum(r, inlier_m).sum(axis=1)
    if voters_m is not None and len(voters_m):
        v = np.asarray(voters_m, dtype=float)
        # Half a vote each: the defining points (the palm) outweigh the voters (the finger joints).
        support = support + 0.5 * (np.abs(np.einsum("mnk,mk->mn", v[None, :, :] - p[tri[:, 0]][:, None, :], n)) <= inlier_m).sum(axis=1)
    # Most support first, then the smaller truncated residual; lexsort keeps the first on ties.
    best_i = np.lexsort((cost, -support))[0]
    best = r[best_i] <= inlier_m
    for _ in range(2):
        if best.sum() < 3:
            break
        c, n, _ = fit_plane_svd(p[best])
        best = np.abs((p - c) @ n) <= inlier_m
    return best


def _ray_plane(ray: NDArray, c: NDArray, n: NDArray) -> float | None:
    """Depth d with d * ray on the plane (c, n), or None when the ray runs (nearly) along the plane."""
    denom = float(n @ ray)
    if abs(denom) < 0.05 * np.linalg.norm(ray):
        return None
    d = float(n @ c) / denom
    return d if d > 0 else None


def estimate_hand_pose(detection: HandDetection | None, frame: RGBDFrame,
                       config: HandPoseConfig = HandPoseConfig(),
                       not_hand: NDArray[np.bool_] | None = None) -> HandObservation:
    """The hand's position, plane and frame in `frame`'s camera frame.

    `not_hand`: an H x W mask of pixels known to show something else (the held object's mask):
    keypoints on it get no depth, since their depth is the object's, not the hand's.

    Raises NoHandError (no detection, score below `min_score`, or the hand outside the image),
    TooFewKeypointsError (fewer than `min_plane_keypoints` non-fingertip keypoints with depth on one
    plane) and HandDepthMissingError (no depth of the hand at the position pixel, and
    `plane_fallback` off or the plane seen edge-on).
    """
    if detection is None:
        raise NoHandError(f"no hand detected in the frame of camera {frame.camera_name!r}")
    if detection.score < config.min_score:
        raise NoHandError(f"hand detected with score {detection.score:.2f}, below min_score {config.min_score:.2f}")
    kp = np.asarray(detection.keypoints_px, dtype=float)
    if kp.shape != (NUM_HAND_KEYPOINTS, 2) or not np.all(np.isfinite(kp)):
        raise NoHandError(f"a hand detection needs 21 x 2 finite pixel keypoints, got shape {kp.shape}")
    k = frame.intrinsics
    inside = (kp[:, 0] > -0.5) & (kp[:, 0] < k.width_px - 0.5) & (kp[:, 1] > -0.5) & (kp[:, 1] < k.height_px - 0.5)
    mid_px = (kp[MIDDLE_MCP] + kp[RING_MCP]) / 2
    if not inside[[MIDDLE_MCP, RING_MCP]].all():
        raise NoHandError(f"the hand's knuckles lie outside the {k.width_px}x{k.height_px} image")

    # Per-keypoint depth and 3D position.
    r = config.window_radius_px
    depth = np.array([np.median(d) if len(d := window_depths(frame.depth_m, u, v, r)) else 0.0 for u, v in kp])
    valid = inside & (depth > 0)
    if not_hand is not None:
        if np.shape(not_hand) != frame.depth_m.shape:
            raise ConfigError(f"not_hand must have the frame's shape {frame.depth_m.shape}, got {np.shape(not_hand)}")
        px = np.clip(np.rint(kp).astype(int), 0, [k.width_px - 1, k.height_px - 1])
        valid &= ~np.asarray(not_hand, bool)[px[:, 1], px[:, 0]]
    rays = pixel_rays(kp[:, 0], kp[:, 1], k)
    # Depth is read around the nearest pixel, so the point is deprojected through that pixel's
    # centre: it lies on the surface even where the surface is steep in the image.
    centre_rays = pixel_rays(np.rint(kp[:, 0]), np.rint(kp[:, 1]), k)
    kp_cam = np.where(valid[:, None], centre_rays * depth[:, None], 0.0)

    # Hand plane over the non-fingertip keypoints (the seed's set), with outliers rejected: the
    # planes through palm keypoints compete for their support (finger joints add half a vote each
    # but define no plane), then every other non-fingertip keypoint on that plane joins the fit.
    # On an open hand that is the seed's plane; on a hand curled around an object the bent finger
    # joints, which would tilt it, drop out.
    cand = np.array([i for i in PLANE_KEYPOINTS if valid[i]], dtype=int)
    palm_cand = np.array([i for i in PALM_KEYPOINTS if valid[i]], dtype=int)
    fingers = np.array([i for i in cand if i not in PALM_KEYPOINTS], dtype=int)
    if len(palm_cand) < config.min_plane_keypoints:
        raise TooFewKeypointsError(f"{len(palm_cand)} palm keypoints have depth ({len(cand)} non-fingertip keypoints in "
                                   f"all); the hand plane needs at least {config.min_plane_keypoints}")
    palm = palm_cand[robust_plane(kp_cam[palm_cand], config.plane_inlier_m, kp_cam[fingers])]
    if len(palm) < config.min_plane_keypoints:
        raise TooFewKeypointsError(f"only {len(palm)} palm keypoints with depth lie on one plane "
                                   f"(within {config.plane_inlier_m * 100:.1f} cm); at least "
                                   f"{config.min_plane_keypoints} are needed")
    plane_inlier = np.zeros(NUM_HAND_KEYPOINTS, dtype=bool)
    plane_inlier[palm] = True
    c, n, _ = fit_plane_svd(kp_cam[plane_inlier])
    if len(fingers):
        plane_inlier[fingers[np.abs((kp_cam[fingers] - c) @ n) <= config.plane_inlier_m]] = True
    c, n, residual = fit_plane_svd(kp_cam[plane_inlier])
    if n @ c > 0:  # z toward the camera (the camera is at the origin)
        n = -n

    # Position: hand-consistent depth at the pixel between the middle and ring knuckles.
    ray_mid = pixel_rays(np.array([mid_px[0]]), np.array([mid_px[1]]), k)[0]
    d_win = window_depths(frame.depth_m, mid_px[0], mid_px[1], r)
    on_hand = d_win[np.abs((d_win[:, None] * ray_mid - c) @ n) <= config.object_reject_m] if len(d_win) else d_win
    d_plane = _ray_plane(ray_mid, c, n)
    if len(on_hand):
        position, source = float(np.median(on_hand)) * ray_mid, "depth"
    elif config.plane_fallback and d_plane is not None:
        position, source = d_plane * ray_mid, "plane"
    else:
        why = ("has no depth reading" if len(d_win) == 0 else
               f"has depths only farther than {config.object_reject_m * 100:.1f} cm from the hand plane (an object in front?)")
        raise HandDepthMissingError(f"the {2 * r + 1}x{2 * r + 1} window at the hand pixel "
                                    f"({mid_px[0]:.0f}, {mid_px[1]:.0f}) {why}; enable plane_fallback to use the hand plane")

    # In-plane x: wrist to middle knuckle, where their rays meet the plane (3D keypoints if edge-on).
    ends = []
    for i in (WRIST, MIDDLE_MCP):
        t = _ray_plane(rays[i], c, n)
        ends.append(t * rays[i] if t is not None else (kp_cam[i] if valid[i] else None))
    x = ends[1] - ends[0] if ends[0] is not None and ends[1] is not None else np.linalg.svd(
        kp_cam[plane_inlier] - c, full_matrices=False)[2][0]
    x = x - (x @ n) * n
    if np.linalg.norm(x) < 1e-6:
        x = np.linalg.svd(kp_cam[plane_inlier] - c, full_matrices=False)[2][0]
        x = x - (x @ n) * n
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(n, x), n])
    T[:3, 3] = position
    return HandObservation(keypoints_px=kp, keypoints_camera_m=kp_cam, keypoint_valid=valid, plane_inlier=plane_inlier,
                           handedness=detection.handedness, score=float(detection.score), position_camera_m=position,
                           T_camera_hand=Pose.from_matrix(T), plane_residual_m=residual, position_source=source,
                           camera_name=frame.camera_name)


__all__ = ["HandPoseConfig", "PALM_KEYPOINTS", "PLANE_KEYPOINTS", "estimate_hand_pose", "fit_plane_svd", "robust_plane", "window_depths"]
