"""The Fed-HANet views (views.py): the jaw width a grasp needs (the narrow side) and the re-projection
of a cloud to a virtual view."""
import numpy as np
import pytest

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.core.geometry import Pose
from handoverkit.pipelines.fed_hanet.views import camera_pose_looking_at, jaw_width_m, render_view


def test_jaw_width_takes_the_narrow_side_of_a_box():
    # the front face of a 12 cm x 5 cm box, 1 mm grid, at x = 0.5 facing -x
    y, z = np.meshgrid(np.arange(-0.06, 0.0601, 0.001), np.arange(-0.025, 0.0251, 0.001))
    face = np.column_stack([np.full(y.size, 0.5), y.ravel(), 1.0 + z.ravel()])
    def grasp(closing_axis):  # approach along +x, 1 cm past the face
        z = np.array([1.0, 0.0, 0.0])
        y = np.asarray(closing_axis, float)
        T = np.eye(4)
        T[:3, :3] = np.column_stack([np.cross(y, z), y, z])
        T[:3, 3] = (0.51, 0.0, 1.0)
        return Pose.from_matrix(T)

    wide, narrow = grasp([0.0, 1.0, 0.0]), grasp([0.0, 0.0, 1.0])
    assert jaw_width_m(face, wide, reach_m=0.07) == pytest.approx(0.12, abs=0.002)
    assert jaw_width_m(face, narrow, reach_m=0.07) == pytest.approx(0.05, abs=0.002)


def test_render_view_reprojects_the_nearest_point_and_leaves_holes_black():
    k = CameraIntrinsics(width_px=40, height_px=30, fx_px=40.0, fy_px=40.0, cx_px=19.5, cy_px=14.5)
    cam = camera_pose_looking_at(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 1.0]))
    pts = np.array([[0.5, 0.0, 1.0], [0.8, 0.0, 1.0]])  # the nearer hides the farther
    rgb, depth = render_view(pts, np.array([[255, 0, 0], [0, 255, 0]], np.uint8), cam, k, splat_px=1)
    assert depth.max() == pytest.approx(0.5) and (depth > 0).sum() == 1
    assert rgb[depth > 0].tolist() == [[255, 0, 0]] and rgb[depth == 0].max() == 0
