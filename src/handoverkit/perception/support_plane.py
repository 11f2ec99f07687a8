"""The dominant support plane (a table) of one depth image, fitted by RANSAC, and every pixel's
height above it.

Robust to what real depth images hold: NaN, zeros and negative values are missing, an H x W x 1
array is taken as H x W, any size works, and an image without enough valid depth (or without a
plane covering a large part of it) gives no plane rather than an error, so that a caller can tell
a tabletop view from a hand-held one.

Thresholds follow the sensor's axial noise, not fixed millimetres: the default is the Kinect v1 /
PrimeSense model of Nguyen, Izadi & Lovell ("Modeling Kinect sensor noise", 3DIMPVT 2012),
sigma(z) = 1.2 mm + 1.9 mm * (z - 0.4 m)^2 (about 1.4 mm at 0.7 m), the same numbers as the
simulator's `kinect-v1` camera model. Camera frame: x right, y down, z forward (metres).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError

__all__ = ["PlaneFitConfig", "SupportPlane", "back_project", "clean_depth", "fit_support_plane", "height_above"]


@dataclass(frozen=True, kw_only=True)
class PlaneFitConfig:
    axial_sigma_base_m: float = 0.0012  # sensor noise model (module doc)
    axial_sigma_quad_m: float = 0.0019  # metres per square metre of (z - axial_z0_m)
    axial_z0_m: float = 0.4
    inlier_sigmas: float = 3.0  # a point within 3 sigma of the plane is on it (99.7 % of a Gaussian)
    iterations: int = 256  # RANSAC trials; with a 30 % inlier share, P(no all-inlier triple) = 0.973^256 < 0.1 %
    max_points: int = 20_000  # points scored per trial (a random subset; the final inliers use every pixel)
    min_inlier_fraction: float = 0.3  # of the valid pixels: below it the "plane" is a wall patch or an object face
    min_valid_px: int = 200  # fewer valid depth pixels: no plane
    seed: int = 0  # RANSAC draws are seeded: the same image gives the same plane

    def __post_init__(self) -> None:
        vals = (self.axial_sigma_base_m, self.axial_sigma_quad_m, self.inlier_sigmas)
        if not all(np.isfinite(v) and v >= 0 for v in vals) or self.inlier_sigmas <= 0:
            raise ConfigError(f"plane fit noise model and inlier_sigmas must be finite and >= 0 (inlier_sigmas > 0), "
                              f"got {vals}")
        if self.iterations < 1 or self.max_points < 3 or self.min_valid_px < 3:
            raise ConfigError(f"iterations >= 1, max_points >= 3 and min_valid_px >= 3 required, got "
                              f"{self.iterations}, {self.max_points}, {self.min_valid_px}")
        if not 0.0 < self.min_inlier_fraction <= 1.0:
            raise ConfigError(f"min_inlier_fraction must lie in (0, 1], got {self.min_inlier_fraction}")

    def sigma_m(self, z_m: NDArray[np.floating] | float) -> NDArray[np.floating] | float:
        """Axial standard deviation of a reading at depth z (metres)."""
        return self.axial_sigma_base_m + self.axial_sigma_quad_m * (np.asarray(z_m) - self.axial_z0_m) ** 2


@dataclass(frozen=True, kw_only=True)
class SupportPlane:
    normal: tuple[float, float, float]  # unit normal, camera frame, pointing to the camera's side
    offset_m: float  # height of a camera-frame point p above the plane: normal . p + offset_m
    inlier_fraction: float  # share of the valid depth pixels on the plane, in [0, 1]
    rms_m: float  # root mean square distance of the inliers to the plane (m)
    depth_m: float  # median depth of the inliers (m), where the noise thresholds are taken

    def height_of(self, points_m: NDArray[np.floating]) -> NDArray[np.float64]:
        """Signed height (m) of ... x 3 camera-frame points above the plane (positive: camera side)."""
        return np.asarray(points_m, np.float64) @ np.asarray(self.normal) + self.offset_m


def clean_depth(depth_m: NDArray[np.floating]) -> NDArray[np.float32]:
    """H x W float32 metres with every missing reading (NaN, inf, <= 0) as 0; H x W x 1 squeezed."""
    depth = np.asarray(depth_m)
    if depth.ndim == 3 and depth.shape[2] == 1:
        depth = depth[:, :, 0]
    if depth.ndim != 2 or depth.dtype.kind not in "fiu":
        raise ConfigError(f"depth must be an H x W (or H x W x 1) array of metres, got shape {depth.shape} "
                          f"{depth.dtype}")
    depth = depth.astype(np.float32, copy=False)
    with np.errstate(invalid="ignore"):
        return np.where(np.isfinite(depth) & (depth > 0), depth, np.float32(0.0)).astype(np.float32)


def back_project(depth_m: NDArray[np.floating], intrinsics: tuple[float, float, float, float]) -> NDArray[np.float64]:
    """H x W x 3 camera-frame points (m) of a cleaned depth image; missing pixels are (0, 0, 0)."""
    fx, fy, cx, cy = (float(v) for v in intrinsics)
    if not (np.isfinite([fx, fy, cx, cy]).all() and fx > 0 and fy > 0):
        raise ConfigError(f"intrinsics must be finite fx, fy, cx, cy with fx, fy > 0, got {intrinsics}")
    h, w = depth_m.shape
    z = depth_m.astype(np.float64)
    u = np.arange(w, dtype=np.float64)[None, :]
    v = np.arange(h, dtype=np.float64)[:, None]
    return np.stack([(u - cx) * z / fx, (v - cy) * z / fy, z], axis=-1)


def _planes_through(tri: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Unit normals (K x 3), offsets (K) and a validity flag of the planes through K point triples."""
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-12
    n[ok] /= norm[ok, None]
    d = -np.einsum("ij,ij->i", n, tri[:, 0])
    return n, d, ok


def _refine(points: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """Least-squares plane (unit normal, offset) through points, by SVD of the centred points."""
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    n = vt[-1]
    return n, float(-n @ centre)


def fit_support_plane(depth_m: NDArray[np.floating], intrinsics: tuple[float, float, float, float],
                      config: PlaneFitConfig | None = None) -> SupportPlane | None:
    """The plane with the most depth pixels within `inlier_sigmas` of it, or None when the image has
    too little valid depth or no plane covers `min_inlier_fraction` of it."""
    cfg = config or PlaneFitConfig()
    depth = clean_depth(depth_m)
    pts = back_project(depth, intrinsics)
    valid = depth > 0
    n_valid = int(valid.sum())
    if n_valid < cfg.min_valid_px:
        return None
    all_pts = pts[valid]
    tol_all = cfg.inlier_sigmas * np.asarray(cfg.sigma_m(all_pts[:, 2]))
    rng = np.random.default_rng(cfg.seed)
    sub = rng.choice(n_valid, size=min(cfg.max_points, n_valid), replace=False)
    sp, tol = all_pts[sub], tol_all[sub]
    best_n: NDArray[np.float64] | None = None
    best_d, best_count = 0.0, -1
    # Trials in blocks: scoring K planes against N points at once is a K x N product, fast in numpy.
    for start in range(0, cfg.iterations, 64):
        k = min(64, cfg.iterations - start)
        tri = sp[rng.integers(0, sp.shape[0], size=(k, 3))]
        n, d, ok = _planes_through(tri)
        if not ok.any():
            continue
        n, d = n[ok], d[ok]
        counts = (np.abs(sp @ n.T + d) <= tol[:, None]).sum(axis=0)
        i = int(np.argmax(counts))
        if counts[i] > best_count:
            best_n, best_d, best_count = n[i], float(d[i]), int(counts[i])
    if best_n is None:
        return None
    # Two least-squares passes on the inliers of every pixel: the sample's plane is only 3 points.
    nf, df = best_n, float(best_d)
    inl = np.abs(all_pts @ nf + df) <= tol_all
    for _ in range(2):
        if inl.sum() < 3:
            return None
        nf, df = _refine(all_pts[inl])
        inl = np.abs(all_pts @ nf + df) <= tol_all
    fraction = float(inl.sum()) / n_valid
    if fraction < cfg.min_inlier_fraction:
        return None
    if df < 0:  # the camera (origin) is at height d: make the camera's side positive
        nf, df = -nf, -df
    res = all_pts[inl] @ nf + df
    return SupportPlane(normal=(float(nf[0]), float(nf[1]), float(nf[2])), offset_m=df, inlier_fraction=fraction,
                        rms_m=float(np.sqrt(np.mean(res ** 2))), depth_m=float(np.median(all_pts[inl, 2])))


def height_above(plane: SupportPlane, depth_m: NDArray[np.floating],
                 intrinsics: tuple[float, float, float, float]) -> NDArray[np.float64]:
    """H x W height (m) of every pixel above the plane; NaN where depth is missing."""
    depth = clean_depth(depth_m)
    h = plane.height_of(back_project(depth, intrinsics))
    h[depth <= 0] = np.nan
    return h
