import numpy as np
import pytest

from handoverkit.core.camera import CameraIntrinsics, points_in_camera, project_world_points
from handoverkit.core.geometry import Pose, euler_xyz_to_quat

K = CameraIntrinsics(width_px=640, height_px=480, fx_px=600.0, fy_px=610.0, cx_px=320.0, cy_px=240.0)
T_WORLD_CAMERA = Pose(position_m=(0.4, -0.6, 1.2), quat_wxyz=tuple(euler_xyz_to_quat(1.9, 0.2, -0.4)))


def test_a_point_on_the_optical_axis_lands_on_the_principal_point():
    on_axis = T_WORLD_CAMERA.transform_points(np.array([0.0, 0.0, 0.75]))
    np.testing.assert_allclose(project_world_points(K, T_WORLD_CAMERA, on_axis), [[320.0, 240.0]], atol=1e-9)


def test_round_trip_through_the_camera_frame():
    p_camera = np.array([[0.1, -0.05, 0.6], [-0.2, 0.1, 1.4], [0.0, 0.0, 2.0]])
    p_world = T_WORLD_CAMERA.transform_points(p_camera)
    back = points_in_camera(T_WORLD_CAMERA, p_world)
    np.testing.assert_allclose(back, p_camera, atol=1e-12)
    np.testing.assert_allclose(back, T_WORLD_CAMERA.inverse().transform_points(p_world), atol=1e-12)
    expected_px = np.stack([600.0 * p_camera[:, 0] / p_camera[:, 2] + 320.0, 610.0 * p_camera[:, 1] / p_camera[:, 2] + 240.0], axis=1)
    np.testing.assert_allclose(project_world_points(K, T_WORLD_CAMERA, p_world), expected_px, atol=1e-8)


def test_one_point_gives_one_row_and_points_behind_the_camera_give_nan():
    behind = T_WORLD_CAMERA.transform_points(np.array([0.1, 0.1, -0.5]))
    assert points_in_camera(T_WORLD_CAMERA, behind).shape == (1, 3)
    px = project_world_points(K, T_WORLD_CAMERA, behind)
    assert px.shape == (1, 2) and np.isnan(px).all()


def test_it_is_the_arithmetic_the_measurements_used_before():
    # (p - t) R, exactly: the figures of the scripts this helper replaced stay the same to the last bit.
    p = np.random.default_rng(0).uniform(-1, 2, (21, 3))
    T = T_WORLD_CAMERA.matrix
    assert np.array_equal(points_in_camera(T_WORLD_CAMERA, p), (p - T[:3, 3]) @ T[:3, :3])


def test_wrong_shapes_are_refused():
    with pytest.raises(ValueError, match="N x 3"):
        points_in_camera(T_WORLD_CAMERA, np.zeros((4, 2)))
    with pytest.raises(ValueError, match="N x 3"):
        points_in_camera(T_WORLD_CAMERA, np.zeros((2, 4, 3)))
