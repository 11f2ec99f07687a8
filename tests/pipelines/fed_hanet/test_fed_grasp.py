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


def _bar_points(y_half_m: float) -> np.ndarray:
    """A bar across the closing axis at the wall 0.5 m in front of the camera, `2 y_half_m` long."""
    y = np.linspace(-y_half_m, y_half_m, max(int(2 * y_half_m / 0.001), 1) + 1)
    return np.column_stack([np.zeros_like(y), y, np.full_like(y, 0.5)])


def test_a_candidate_needs_a_surface_between_the_jaws_and_must_lie_near_the_givers_hand():
    from handoverkit.pipelines.fed_hanet.grasp import choose_in_view

    depth = np.full((30, 40), 0.5, np.float32)
    cand = [ViewCandidate(pixel=(20, 15), theta_deg=90.0, score=0.9)]  # closing along the image's v: world y
    kw = dict(aperture_m=0.08, grasp_depth_m=0.01, jaw_clearance_m=0.005)
    pose = Pose(position_m=(0.0, 0.0, 0.0))
    assert choose_in_view(0, cand, pose, K, depth, _bar_points(0.01), **kw) is not None  # a 2 cm bar
    assert choose_in_view(0, cand, pose, K, depth, _bar_points(0.001), **kw) is None  # a 2 mm sliver
    assert choose_in_view(0, cand, pose, K, depth, np.zeros((0, 3)), **kw) is None  # nothing there
    hand_far = np.array([[0.0, 0.5, 0.5]])  # half a metre off: the candidate is not what the giver holds
    assert choose_in_view(0, cand, pose, K, depth, _bar_points(0.01), hand_m=hand_far, **kw) is None
    hand_near = np.array([[0.0, 0.12, 0.5]])
    near = choose_in_view(0, cand, pose, K, depth, _bar_points(0.01), hand_m=hand_near, **kw)
    assert near is not None and near.opening_m == pytest.approx(0.02 + 2 * 0.005 + 0.01, abs=0.002)  # as wide as needed
    base_behind = np.array([-1.0, 0.0, 0.5])  # the robot's base 1 m from the bar, the hand's fingers 0.1 m nearer
    hand_nearer = np.array([[-0.08, 0.1, 0.5]])
    assert choose_in_view(0, cand, pose, K, depth, _bar_points(0.01), hand_m=hand_nearer, base_m=base_behind, **kw) is None
    base_ahead = np.array([1.0, 0.0, 0.5])  # from the other side the bar is the nearer
    assert choose_in_view(0, cand, pose, K, depth, _bar_points(0.01), hand_m=hand_nearer, base_m=base_ahead, **kw) is not None


def test_a_keypoint_lifted_onto_what_lies_behind_the_finger_is_left_out():
    from handoverkit.pipelines.fed_hanet.perception import hand_points_m

    k = CameraIntrinsics(width_px=64, height_px=48, fx_px=50.0, fy_px=50.0, cx_px=31.5, cy_px=23.5)
    depth = np.full((48, 64), 0.5, np.float32)
    depth[:, 48:] = 1.2  # the fingertip's window shows only the wall behind it
    frame = RGBDFrame(rgb=np.zeros((48, 64, 3), np.uint8), depth_m=depth, intrinsics=k,
                      T_world_camera=Pose(position_m=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0)))
    kps = np.tile([10.0, 10.0], (21, 1))
    kps[5:9, 0] = [20, 30, 40, 55]  # the index's tip over the wall
    pts = hand_points_m(frame, [kps])
    assert len(pts) > 0 and pts[:, 2].max() < 0.55


def test_the_gripper_body_is_its_palm_behind_narrow_fingers():
    from handoverkit.pipelines.fed_hanet.grasp import gripper_clear_of

    tcp = Pose(position_m=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0))  # z the approach, y the closing axis
    kw = dict(opening_m=0.04, clearance_m=0.0)
    assert not gripper_clear_of(np.array([[0.0, 0.08, -0.07]]), tcp, **kw)  # beside the fingers, level with the palm
    assert gripper_clear_of(np.array([[0.0, 0.08, -0.02]]), tcp, **kw)  # beside the fingers, ahead of the palm
    assert not gripper_clear_of(np.array([[0.0, 0.03, -0.02]]), tcp, **kw)  # on a finger
    assert gripper_clear_of(np.array([[0.05, 0.0, -0.07]]), tcp, **kw)  # past the palm's 2.2 cm half depth
