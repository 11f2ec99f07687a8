"""The Fed-HANet grasp choice (grasp.py), pure functions."""
import numpy as np
import pytest

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.geometry import Pose
from handoverkit.pipelines.fed_hanet.grasp import backed_off, flipped, followed_target
from handoverkit.pipelines.fed_hanet.views import ViewCandidate

K = CameraIntrinsics(width_px=40, height_px=30, fx_px=40.0, fy_px=40.0, cx_px=19.5, cy_px=14.5)


def _frame(depth_m: float) -> RGBDFrame:
    return RGBDFrame(rgb=np.zeros((30, 40, 3), np.uint8), depth_m=np.full((30, 40), depth_m, np.float32), intrinsics=K,
                     T_world_camera=Pose(position_m=(0.0, 0.0, 0.0)), camera_name="wrist", timestamp_s=0.0)


def test_the_pregrasp_backs_off_along_the_tool_axis_and_the_half_turn_keeps_the_position():
    pose = Pose(position_m=(0.5, 0.0, 1.0))
    assert backed_off(pose, 0.04).position_m == pytest.approx((0.5, 0.0, 0.96))
    turned = flipped(pose)
    assert turned.position_m == pytest.approx(pose.position_m) and np.allclose(turned.rotation, np.diag([-1.0, -1.0, 1.0]))


def test_the_closed_loop_steps_toward_a_near_target_at_most_max_step_and_ignores_a_far_one():
    cand = [ViewCandidate(pixel=(20, 15), theta_deg=0.0, score=0.9)]
    frame = _frame(0.5)
    seen = followed_target(cand, frame, np.array([0.0, 0.0, 0.5]), gate_m=0.03, max_step_m=0.005)
    surface_now = seen[1] - seen[0]  # where the target was
    assert np.allclose(surface_now, [0.0, 0.0, 0.5]) and np.linalg.norm(seen[0]) == pytest.approx(0.005)
    near = followed_target(cand, frame, seen[1], gate_m=0.03, max_step_m=0.5)  # within one step: the whole way
    assert np.linalg.norm(near[0]) < 0.01
    assert followed_target(cand, frame, np.array([0.0, 0.0, 0.6]), gate_m=0.03, max_step_m=0.005) is None
    assert followed_target(cand, _frame(0.0), np.array([0.0, 0.0, 0.5]), gate_m=0.03, max_step_m=0.005) is None  # no depth
