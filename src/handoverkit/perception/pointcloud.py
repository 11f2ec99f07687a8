"""Point clouds from depth images, farthest-point sampling, KD-tree radius filtering and
two-camera fusion refined by ICP (the dexterous seed, 002, section V-B).

Depth 0 (or non-finite) is no reading and yields no point. Clouds carry the name of their frame:
a camera's clouds are in its optical frame (z forward, x right, y down), named after the camera.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import ConfigError, TooFewPointsError
from handoverkit.core.geometry import Pose
from handoverkit.core.observations import PointCloud

FPS_SAMPLES = 256  # seed 002, V-B: 256 points sampled on the hand and object clouds
RADIUS_M = 0.03  # seed 002, V-B: KD-tree radius of 3 cm


def deproject_pixels(u_px: NDArray, v_px: NDArray, depth_m: NDArray, intrinsics: CameraIntrinsics) -> NDArray[np.float64]:
    """N x 3 optical-frame points of pixels (u right, v down) at depths along the optical axis."""
    k = intrinsics
    z = np.asarray(depth_m, dtype=float)
    x = (np.asarray(u_px, dtype=float) - k.cx_px) * z / k.fx_px
    y = (np.asarray(v_px, dtype=float) - k.cy_px) * z / k.fy_px
    return np.stack([x, y, z], axis=-1)


def pixel_rays(u_px: NDArray, v_px: NDArray, intrinsics: CameraIntrinsics) -> NDArray[np.float64]:
    """N x 3 ray directions with z = 1 through pixels (so a point at depth d is d * ray)."""
    return deproject_pixels(u_px, v_px, np.ones(np.shape(u_px)), intrinsics)


def depth_to_points(depth_m: NDArray, intrinsics: CameraIntrinsics, mask: NDArray[np.bool_] | None = None
                    ) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.intp]]:
    """Points (N x 3, optical frame) of the valid pixels of `depth_m` inside `mask`, and their rows and columns."""
    d = np.asarray(depth_m, dtype=np.float64)
    shape = (intrinsics.height_px, intrinsics.width_px)
    if d.shape != shape:
        raise ConfigError(f"depth must be {shape[0]}x{shape[1]} to match the intrinsics, got {d.shape}")
    valid = np.isfinite(d) & (d > 0)
    if mask is not None:
        if np.shape(mask) != shape:
            raise ConfigError(f"mask must be {shape[0]}x{shape[1]}, got {np.shape(mask)}")
        valid &= np.asarray(mask, dtype=bool)
    rows, cols = np.nonzero(valid)
    return deproject_pixels(cols, rows, d[rows, cols], intrinsics), rows, cols


def cloud_from_frame(frame: RGBDFrame, mask: NDArray[np.bool_] | None = None, *, in_world: bool = False,
                     with_colors: bool = True) -> PointCloud:
    """The frame's valid depth pixels (inside `mask`) as a cloud in the camera frame, or in "world"."""
    pts, rows, cols = depth_to_points(frame.depth_m, frame.intrinsics, mask)
    cloud = PointCloud(points_m=pts, frame=frame.camera_name,
                       colors_rgb=frame.rgb[rows, cols] if with_colors else None)
    return cloud.transformed(frame.T_world_camera, "world") if in_world else cloud


def farthest_point_sampling(points_m: NDArray, n: int = FPS_SAMPLES, *, seed: int = 0) -> NDArray[np.intp]:
    """Indices of `n` points spread by iterative farthest-point sampling (no voxel grid).

    Deterministic: the first point is drawn by `seed`, every next one is the point farthest from
    those chosen (ties go to the lowest index). With `n >= len(points_m)` every index is returned.
    """
    p = np.asarray(points_m, dtype=float)
    if n < 1:
        raise ConfigError(f"n must be at least 1, got {n}")
    if len(p) <= n:
        return np.arange(len(p))
    chosen = np.empty(n, dtype=np.intp)
    chosen[0] = np.random.default_rng(seed).integers(len(p))
    dist = np.sum((p - p[chosen[0]]) ** 2, axis=1)
    for i in range(1, n):
        chosen[i] = int(np.argmax(dist))
        np.minimum(dist, np.sum((p - p[chosen[i]]) ** 2, axis=1), out=dist)
    return chosen


def near_mask(points_m: NDArray, reference_m: NDArray, radius_m: float = RADIUS_M) -> NDArray[np.bool_]:
    """Which of `points_m` lie within `radius_m` of any reference point (a KD-tree on the references)."""
    p = np.atleast_2d(np.asarray(points_m, dtype=float))
    ref = np.atleast_2d(np.asarray(reference_m, dtype=float))
    if radius_m <= 0:
        raise ConfigError(f"radius_m must be positive, got {radius_m}")
    if len(p) == 0 or len(ref) == 0 or ref.shape[1] == 0:
        return np.zeros(len(p), dtype=bool)
    dist, _ = cKDTree(ref).query(p, k=1, distance_upper_bound=radius_m)
    return np.isfinite(dist) & (dist <= radius_m)


def remove_statistical_outliers(cloud: PointCloud, *, k: int = 10, std_ratio: float = 2.0) -> PointCloud:
    """Drop points whose mean distance to their `k` nearest neighbours exceeds the cloud's mean of
    that distance by more than `std_ratio` standard deviations (the filter PCL and Open3D call
    statistical outlier removal): flying pixels at depth edges end up far from the object."""
    if k < 1 or std_ratio <= 0:
        raise ConfigError(f"k must be >= 1 and std_ratio positive, got {k}, {std_ratio}")
    if len(cloud) <= k:
        return cloud
    dist, _ = cKDTree(cloud.points_m).query(cloud.points_m, k=k + 1)
    mean = dist[:, 1:].mean(axis=1)
    return cloud.select(mean <= mean.mean() + std_ratio * mean.std())


def largest_cluster(cloud: PointCloud, *, radius_m: float = 0.01) -> PointCloud:
    """The largest Euclidean cluster: points joined when closer than about `radius_m` (PCL's
    Euclidean cluster extraction). A held object is one connected surface; stray patches of
    background or hand that survived the mask are separate clusters, and one of them would
    stretch a box. The points are first binned into voxels of half the radius and the voxels
    joined when their centres are within `radius_m`: a depth camera puts hundreds of points
    within 1 cm of each other at arm's length, and joining them point by point cost 15-45 ms
    for a few thousand points, against about 2 ms for the voxels."""
    if radius_m <= 0:
        raise ConfigError(f"radius_m must be positive, got {radius_m}")
    if len(cloud) < 2:
        return cloud
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    cells = np.floor(cloud.points_m / (radius_m / 2)).astype(np.int64)
    voxels, member = np.unique(cells, axis=0, return_inverse=True)
    member = member.reshape(-1)
    centres = np.zeros((len(voxels), 3))
    np.add.at(centres, member, cloud.points_m)
    counts = np.bincount(member, minlength=len(voxels))
    centres /= counts[:, None]
    pairs = cKDTree(centres).query_pairs(radius_m, output_type="ndarray")
    n = len(voxels)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)) if len(pairs) else coo_matrix((n, n))
    _, label = connected_components(graph, directed=False)
    sizes = np.bincount(label, weights=counts)
    return cloud.select(label[member] == int(np.argmax(sizes)))


def extract_object_points(scene: PointCloud, hand: PointCloud, obj: PointCloud, *, radius_m: float = RADIUS_M,
                          n_samples: int = FPS_SAMPLES, seed: int = 0) -> PointCloud:
    """Seed 002, V-B: the scene points within `radius_m` of the (coarse) object points and not within
    `radius_m` of the (coarse) hand points. Both query clouds are first reduced to `n_samples` points
    by farthest-point sampling. All three clouds must share one frame."""
    frames = {scene.frame, hand.frame, obj.frame}
    if len(frames) != 1:
        raise ConfigError(f"scene, hand and object clouds must share one frame, got {sorted(frames)}")
    if len(obj) == 0:
        raise TooFewPointsError("the coarse object cloud is empty: nothing to extract object points around")
    h = hand.points_m[farthest_point_sampling(hand.points_m, n_samples, seed=seed)] if len(hand) else np.zeros((0, 3))
    o = obj.points_m[farthest_point_sampling(obj.points_m, n_samples, seed=seed)]
    keep = near_mask(scene.points_m, o, radius_m) & ~near_mask(scene.points_m, h, radius_m)
    return scene.select(keep)


# ---- ICP registration between cameras ---------------------------------------------------------

def _o3d_cloud(points_m: NDArray, normals_radius_m: float | None = None):
    import open3d as o3d

    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.array(points_m, dtype=float)))
    if normals_radius_m is not None:
        pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=normals_radius_m, max_nn=30))
    return pc


def _point_to_point():
    import open3d as o3d
    return o3d.pipelines.registration.TransformationEstimationPointToPoint()


def _point_to_plane():
    import open3d as o3d
    return o3d.pipelines.registration.TransformationEstimationPointToPlane()


ICP_METHODS: dict[str, Callable] = {"point-to-plane": _point_to_plane, "point-to-point": _point_to_point}


@dataclass(frozen=True, kw_only=True)
class Registration:
    """An ICP result: `T_target_source` maps the source cloud onto the target cloud."""

    T_target_source: Pose
    fitness: float  # fraction of source points with a correspondence within the distance
    inlier_rmse_m: float


def icp(source: PointCloud, target: PointCloud, *, init: Pose | None = None, method: str = "point-to-plane",
        max_correspondence_m: float = 0.02, max_iterations: int = 50, normals_radius_m: float = 0.03,
        min_points: int = 10) -> Registration:
    """Refine the transform taking `source` onto `target` by Open3D's ICP (imported here)."""
    import open3d as o3d

    if method not in ICP_METHODS:
        raise ConfigError(f"unknown ICP method {method!r}; accepted: {', '.join(ICP_METHODS)}")
    for name, c in (("source", source), ("target", target)):
        if len(c) < min_points:
            raise TooFewPointsError(f"ICP {name} cloud has {len(c)} points; at least {min_points} are needed")
    if max_correspondence_m <= 0 or max_iterations < 1:
        raise ConfigError("max_correspondence_m must be positive and max_iterations at least 1")
    init_T = np.eye(4) if init is None else init.matrix
    needs_normals = method == "point-to-plane"
    result = o3d.pipelines.registration.registration_icp(
        _o3d_cloud(source.points_m), _o3d_cloud(target.points_m, normals_radius_m if needs_normals else None),
        max_correspondence_m, init_T, ICP_METHODS[method](),
        o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=max_iterations))
    return Registration(T_target_source=Pose.from_matrix(np.asarray(result.transformation)),
                        fitness=float(result.fitness), inlier_rmse_m=float(result.inlier_rmse))


@dataclass(frozen=True, kw_only=True)
class Fusion:
    cloud: PointCloud  # both cameras' points in the world, the moving camera's corrected
    T_correction: Pose  # world-frame correction applied to the moving camera's cloud
    registration: Registration


def fuse_two_cameras(reference: RGBDFrame | PointCloud, moving: RGBDFrame | PointCloud, *,
                     method: str = "point-to-plane", max_correspondence_m: float = 0.02,
                     max_iterations: int = 50) -> Fusion:
    """Seed 002, V-B: both cameras' clouds into the world through their extrinsics, then ICP refines
    the `moving` (low-precision) camera's cloud onto the `reference` (high-precision) one, absorbing
    calibration error. Frames are deprojected whole; pass clouds to fuse regions only."""
    ref = reference if isinstance(reference, PointCloud) else cloud_from_frame(reference, in_world=True)
    mov = moving if isinstance(moving, PointCloud) else cloud_from_frame(moving, in_world=True)
    if ref.frame != "world" or mov.frame != "world":
        raise ConfigError(f"clouds to fuse must be in the 'world' frame, got {ref.frame!r} and {mov.frame!r}")
    reg = icp(mov, ref, method=method, max_correspondence_m=max_correspondence_m, max_iterations=max_iterations)
    corrected = mov.transformed(reg.T_target_source, "world")
    return Fusion(cloud=PointCloud.concatenate([ref, corrected]), T_correction=reg.T_target_source, registration=reg)


__all__ = ["FPS_SAMPLES", "Fusion", "ICP_METHODS", "RADIUS_M", "Registration", "cloud_from_frame",
           "deproject_pixels", "depth_to_points", "extract_object_points", "farthest_point_sampling",
           "fuse_two_cameras", "icp", "near_mask", "pixel_rays", "remove_statistical_outliers"]
