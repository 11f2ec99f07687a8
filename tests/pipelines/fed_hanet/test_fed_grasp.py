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


def test_a_finger_where_the_jaws_pass_or_close_rules_the_grasp_out_and_one_beside_them_does_not():
    from handoverkit.pipelines.fed_hanet.grasp import jaws_clear_of

    grasp = Pose(position_m=(0.5, 0.0, 1.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0))  # z the approach, y the closing axis
    between_pads = np.array([[0.5, 0.03, 1.0]])
    on_the_way_in = np.array([[0.5, 0.0, 0.97]])
    beside = np.array([[0.56, 0.0, 1.0]])  # 6 cm off the pads' width
    behind = np.array([[0.5, 0.0, 1.05]])  # past the pads' front edge
    kw = dict(aperture_m=0.08, approach_m=0.04, clearance_m=0.01)
    assert not jaws_clear_of(between_pads, grasp, **kw) and not jaws_clear_of(on_the_way_in, grasp, **kw)
    assert jaws_clear_of(beside, grasp, **kw) and jaws_clear_of(behind, grasp, **kw)
    assert jaws_clear_of(np.zeros((0, 3)), grasp, **kw)


def test_fingers_are_lifted_by_depth_along_each_finger_and_a_keypoint_without_depth_is_left_out():
    from handoverkit.pipelines.fed_hanet.perception import hand_points_m

    k = CameraIntrinsics(width_px=64, height_px=48, fx_px=50.0, fy_px=50.0, cx_px=31.5, cy_px=23.5)
    depth = np.full((48, 64), 0.5, np.float32)
    depth[:, 40:] = 0.0  # no depth on the right
    frame = RGBDFrame(rgb=np.zeros((48, 64, 3), np.uint8), depth_m=depth, intrinsics=k,
                      T_world_camera=Pose(position_m=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0)))
    kps = np.tile([10.0, 10.0], (21, 1))
    kps[1:5, 0] = [12, 14, 16, 18]  # the thumb runs right from the wrist
    kps[5:9, 0] = [50, 52, 54, 56]  # the index has no depth
    pts = hand_points_m(frame, [kps])
    assert len(pts) > 0 and np.allclose(pts[:, 2], 0.5)
    assert pts[:, 0].max() < (20 - k.cx_px) * 0.5 / k.fx_px  # nothing of the index, which has no depth


def test_a_reach_through_the_givers_hand_is_not_clear_and_one_beside_it_is():
    from handoverkit.pipelines.fed_hanet.grasp import reach_clear_of

    pre = Pose(position_m=(0.5, 0.0, 1.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0))
    home = np.array([0.3, 0.0, 1.0])
    hand_on_the_way = np.array([[0.4, 0.0, 1.0]])
    hand_aside = np.array([[0.4, 0.2, 1.0]])
    assert not reach_clear_of(hand_on_the_way, home, pre, clearance_m=0.01)
    assert reach_clear_of(hand_aside, home, pre, clearance_m=0.01)
