import numpy as np
import pytest

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import ConfigError, TooFewPointsError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, rotation_angle_rad
from handoverkit.core.observations import PointCloud
from handoverkit.perception.pointcloud import (
    cloud_from_frame,
    depth_to_points,
    extract_object_points,
    farthest_point_sampling,
    fuse_two_cameras,
    icp,
    near_mask,
)

K = CameraIntrinsics(width_px=64, height_px=48, fx_px=60.0, fy_px=60.0, cx_px=31.5, cy_px=23.5)


def test_deprojection_round_trips_through_projection_and_skips_holes():
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.5, 2.0, (48, 64)).astype(np.float32)
    depth[10:20, 5:9] = 0.0
    pts, rows, cols = depth_to_points(depth, K)
    assert len(pts) == 64 * 48 - 40
    np.testing.assert_allclose(K.project(pts), np.stack([cols, rows], axis=1), atol=1e-4)
    np.testing.assert_allclose(pts[:, 2], depth[rows, cols], rtol=1e-6)
    T = Pose(position_m=(1.0, 0.0, 0.5), quat_wxyz=tuple(axis_angle_to_quat([0, 1, 0], 0.4)))
    frame = RGBDFrame(rgb=np.full((48, 64, 3), 7, np.uint8), depth_m=depth, intrinsics=K, T_world_camera=T)
    world = cloud_from_frame(frame, in_world=True)
    assert world.frame == "world" and (world.colors_rgb == 7).all()
    np.testing.assert_allclose(world.points_m, pts @ T.rotation.T + T.position_m, atol=1e-9)
    with pytest.raises(ConfigError, match="match the intrinsics"):
        depth_to_points(depth[:10], K)


def test_farthest_point_sampling_is_deterministic_and_spread():
    rng = np.random.default_rng(1)
    # A dense blob and four far corners: FPS must pick the corners among its first samples.
    pts = np.concatenate([rng.normal(0, 0.01, (2000, 3)), [[1, 1, 0], [-1, 1, 0], [1, -1, 0], [-1, -1, 0]]])
    idx = farthest_point_sampling(pts, 256, seed=3)
    assert len(idx) == 256 == len(set(idx.tolist()))
    assert np.array_equal(idx, farthest_point_sampling(pts, 256, seed=3))
    assert set(range(2000, 2004)) <= set(idx[:6].tolist())
    assert np.array_equal(farthest_point_sampling(pts[:10], 256), np.arange(10))


def test_kd_tree_filter_removes_hand_neighbourhood_and_keeps_object():
    rng = np.random.default_rng(2)
    hand = rng.uniform([-0.1, -0.05, 0], [0.1, 0.05, 0.0], (3000, 3))  # a flat palm at z = 0
    obj = rng.uniform([-0.02, -0.02, 0.0], [0.02, 0.02, 0.1], (3000, 3))  # a stick standing on it
    scene = PointCloud(points_m=np.concatenate([hand, obj]), frame="world")
    coarse_hand = PointCloud(points_m=hand[::7] + 0.002, frame="world")
    coarse_obj = PointCloud(points_m=obj[::7] - 0.002, frame="world")
    out = extract_object_points(scene, coarse_hand, coarse_obj, radius_m=0.03)
    z = out.points_m[:, 2]
    # Kept: object points more than ~3 cm above the palm; all else within 3 cm of the hand is gone.
    assert len(out) > 1000 and z.min() > 0.025 and np.abs(out.points_m[:, :2]).max() <= 0.02 + 1e-9
    assert near_mask(np.array([[0, 0, 0.029], [0, 0, 0.031]]), np.zeros((1, 3)), 0.03).tolist() == [True, False]
    with pytest.raises(TooFewPointsError):
        extract_object_points(scene, coarse_hand, PointCloud(points_m=np.zeros((0, 3)), frame="world"))


def _corner_cloud(n=1500, seed=0):
    """Three orthogonal walls and a ball: well constrained for ICP in all six degrees of freedom."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 0.4, (n, 2))
    walls = [np.column_stack([a[:, 0], a[:, 1], np.zeros(n)]), np.column_stack([a[:, 0], np.zeros(n), a[:, 1]]),
             np.column_stack([np.zeros(n), a[:, 0], a[:, 1]])]
    d = rng.normal(size=(n, 3))
    ball = 0.05 * d / np.linalg.norm(d, axis=1, keepdims=True) + [0.2, 0.2, 0.2]
    return np.concatenate(walls + [ball])


@pytest.mark.parametrize("method", ["point-to-plane", "point-to-point"])
def test_icp_recovers_a_small_calibration_error(method):
    ref = PointCloud(points_m=_corner_cloud(seed=0), frame="world")
    err = Pose(position_m=(0.01, -0.008, 0.006), quat_wxyz=tuple(axis_angle_to_quat([1, 2, 3], np.radians(2.0))))
    moving = PointCloud(points_m=_corner_cloud(seed=1), frame="world").transformed(err, "world")
    fused = fuse_two_cameras(ref, moving, method=method, max_correspondence_m=0.03, max_iterations=60)
    T = fused.T_correction.compose(err)  # should be the identity
    assert np.linalg.norm(T.position_m) < 2e-3 and np.degrees(rotation_angle_rad(np.eye(3), T.rotation)) < 0.3
    assert fused.registration.fitness > 0.95 and len(fused.cloud) == len(ref) + len(moving)
    with pytest.raises(ConfigError, match="accepted: point-to-plane, point-to-point"):
        icp(moving, ref, method="generalized")
    with pytest.raises(TooFewPointsError):
        icp(moving.select(np.arange(3)), ref)


def test_largest_cluster_keeps_the_object_and_drops_stray_patches():
    from handoverkit.perception.pointcloud import largest_cluster

    rng = np.random.default_rng(0)
    # a dense 4 x 4 cm surface patch (2 mm spacing) with a 1.5 cm gap to a second, smaller patch
    g = np.arange(0, 0.04, 0.002)
    surface = np.array([(x, y, 0.6) for x in g for y in g]) + rng.normal(0, 0.0005, (len(g) ** 2, 3))
    patch = surface[:100] + [0.055, 0, 0]
    cloud = PointCloud(points_m=np.vstack([surface, patch]), frame="cam")
    kept = largest_cluster(cloud, radius_m=0.01)
    assert len(kept) == len(surface)
    assert len(largest_cluster(cloud, radius_m=0.03)) == len(cloud)  # a radius over the gap joins them
    with pytest.raises(ConfigError):
        largest_cluster(cloud, radius_m=0.0)

