import numpy as np
import pytest

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import HandDepthMissingError, NoHandError, TooFewKeypointsError
from handoverkit.core.geometry import Pose, axis_angle_to_quat
from handoverkit.perception.hand_pose import HandPoseConfig, estimate_hand_pose
from handoverkit.perception.hands_mediapipe import HandDetection

K = CameraIntrinsics(width_px=320, height_px=240, fx_px=300.0, fy_px=300.0, cx_px=159.5, cy_px=119.5)


def _template():
    """21 keypoints of a flat open right hand in its own frame (x: wrist to fingers, metres)."""
    kp = np.zeros((21, 3))
    kp[1:5, :2] = [[0.03, 0.035], [0.05, 0.06], [0.065, 0.08], [0.08, 0.095]]
    for f, y in enumerate((0.033, 0.011, -0.011, -0.033)):
        base = 5 + 4 * f
        kp[base:base + 4, 0] = 0.09 + np.cumsum([0.0, 0.045, 0.025, 0.026])
        kp[base:base + 4, 1] = y
    return kp


def _plane_scene(normal_tilt_deg=30.0, distance_m=0.6):
    """A hand plane tilted about the camera's x axis, its normal toward the camera, as a depth image."""
    R = Pose(position_m=(0, 0, 0), quat_wxyz=tuple(axis_angle_to_quat([1, 0, 0], np.radians(180 - normal_tilt_deg)))).rotation
    origin = np.array([-0.05, 0.0, distance_m])
    kp_cam = _template() @ R.T + origin
    n = R[:, 2]
    v, u = np.mgrid[0:K.height_px, 0:K.width_px]
    rays = np.stack([(u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px, np.ones_like(u, float)], axis=-1)
    depth = ((n @ origin) / (rays @ n)).astype(np.float32)
    frame = RGBDFrame(rgb=np.zeros((K.height_px, K.width_px, 3), np.uint8), depth_m=depth, intrinsics=K,
                      T_world_camera=Pose(position_m=(0, 0, 0)))
    det = HandDetection(keypoints_px=K.project(kp_cam), keypoints_norm_z=np.zeros(21), handedness="Right", score=0.9)
    return frame, det, kp_cam, n, R


def _with_depth(frame, depth):
    return RGBDFrame(rgb=frame.rgb, depth_m=depth.astype(np.float32), intrinsics=frame.intrinsics,
                     T_world_camera=frame.T_world_camera)


def _deg(a, b):
    return np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


def test_synthetic_plane_recovers_position_normal_and_in_plane_axis():
    frame, det, kp_cam, n, R = _plane_scene()
    obs = estimate_hand_pose(det, frame)
    assert np.linalg.norm(obs.position_camera_m - (kp_cam[9] + kp_cam[13]) / 2) < 1e-3
    assert _deg(obs.normal_camera, n) < 0.1 and obs.normal_camera @ obs.position_camera_m < 0  # toward the camera
    assert _deg(obs.T_camera_hand.rotation[:, 0], kp_cam[9] - kp_cam[0]) < 0.5  # wrist -> middle knuckle
    assert obs.plane_residual_m < 1e-3 and obs.plane_inlier.sum() == 16 and not obs.plane_inlier[[4, 8, 12, 16, 20]].any()
    assert obs.position_source == "depth" and obs.keypoint_valid.all()


def test_object_in_front_of_knuckles_and_thumb_is_rejected():
    frame, det, kp_cam, n, R = _plane_scene()
    depth = frame.depth_m.copy()
    # A ball 4 cm nearer than the hand covers the knuckle midpoint and the thumb's keypoints 2 and 3.
    v, u = np.mgrid[0:K.height_px, 0:K.width_px]
    for c in ((det.keypoints_px[9] + det.keypoints_px[13]) / 2, det.keypoints_px[2], det.keypoints_px[3]):
        depth[(u - c[0]) ** 2 + (v - c[1]) ** 2 <= 8 ** 2] -= 0.04
    obs = estimate_hand_pose(det, _with_depth(frame, depth))
    assert not obs.plane_inlier[[2, 3, 9, 13]].any() and obs.plane_inlier.sum() == 12
    assert _deg(obs.normal_camera, n) < 0.5
    assert obs.position_source == "plane"
    assert np.linalg.norm(obs.position_camera_m - (kp_cam[9] + kp_cam[13]) / 2) < 2e-3
    with pytest.raises(HandDepthMissingError, match="farther than 2.0 cm from the hand plane"):
        estimate_hand_pose(det, _with_depth(frame, depth), HandPoseConfig(plane_fallback=False))


def test_keypoints_on_a_known_object_mask_get_no_depth():
    """An object pressed against the palm, tilted: its surface lends three knuckles a plane of its
    own; told where the object is, the fit keeps to the hand."""
    frame, det, kp_cam, n, R = _plane_scene()
    depth = frame.depth_m.copy()
    v, u = np.mgrid[0:K.height_px, 0:K.width_px]
    on_object = np.zeros(depth.shape, bool)
    for i in (9, 13, 17):
        c = det.keypoints_px[i]
        disc = (u - c[0]) ** 2 + (v - c[1]) ** 2 <= 6 ** 2
        depth[disc] -= 0.03 + 0.01 * (c[0] - det.keypoints_px[0][0]) / 40.0  # a tilted surface in front
        on_object |= disc
    obs = estimate_hand_pose(det, _with_depth(frame, depth), not_hand=on_object)
    assert not obs.keypoint_valid[[9, 13, 17]].any() and obs.keypoint_valid[[0, 1, 2, 5]].all()
    assert _deg(obs.normal_camera, n) < 0.5
    with pytest.raises(Exception, match="not_hand must have"):
        estimate_hand_pose(det, frame, not_hand=on_object[:10])


def test_holes_at_the_hand_pixel():
    frame, det, kp_cam, n, R = _plane_scene()
    mid = np.rint((det.keypoints_px[9] + det.keypoints_px[13]) / 2).astype(int)
    depth = frame.depth_m.copy()
    depth[mid[1] - 1:mid[1] + 2, mid[0] - 1:mid[0] + 2] = 0  # a small hole: the window's median still reads
    obs = estimate_hand_pose(det, _with_depth(frame, depth))
    assert obs.position_source == "depth" and np.linalg.norm(obs.position_camera_m - (kp_cam[9] + kp_cam[13]) / 2) < 2e-3
    depth[mid[1] - 6:mid[1] + 7, mid[0] - 6:mid[0] + 7] = 0  # a hole larger than the window
    with pytest.raises(HandDepthMissingError, match="no depth reading"):
        estimate_hand_pose(det, _with_depth(frame, depth), HandPoseConfig(plane_fallback=False))


def test_no_hand_and_too_few_keypoints():
    frame, det, _, _, _ = _plane_scene()
    with pytest.raises(NoHandError, match="no hand"):
        estimate_hand_pose(None, frame)
    with pytest.raises(NoHandError, match="min_score"):
        estimate_hand_pose(det, frame, HandPoseConfig(min_score=0.95))
    off = HandDetection(keypoints_px=det.keypoints_px + 1000, keypoints_norm_z=np.zeros(21), handedness="Right", score=0.9)
    with pytest.raises(NoHandError, match="outside"):
        estimate_hand_pose(off, frame)
    depth = np.zeros_like(frame.depth_m)
    for i in (0, 5, 9):  # depth only around three keypoints
        u, v = np.rint(det.keypoints_px[i]).astype(int)
        depth[v - 3:v + 4, u - 3:u + 4] = frame.depth_m[v - 3:v + 4, u - 3:u + 4]
    with pytest.raises(TooFewKeypointsError, match="3 palm keypoints have depth"):
        estimate_hand_pose(det, _with_depth(frame, depth))


@pytest.mark.parametrize("camera", ["front", "side"])
@pytest.mark.sim
def test_rendered_open_palm_matches_ground_truth(open_palm, camera):
    view = open_palm[camera]
    obs = estimate_hand_pose(view.detection, view.frame)
    mid_px = (view.detection.keypoints_px[9] + view.detection.keypoints_px[13]) / 2
    # The seed's position is the palm surface seen at the knuckle-midpoint pixel ...
    assert np.linalg.norm(obs.position_camera_m - view.surface_point(mid_px)) < 0.015
    # ... which lies a palm half-thickness (1.1 cm) off the skeleton's knuckle midpoint along the
    # normal, and more along an oblique ray (1.5 cm 'front', 2.3 cm 'side' when written).
    assert np.linalg.norm(obs.position_camera_m - (view.kp_camera_m[9] + view.kp_camera_m[13]) / 2) < 0.03
    assert _deg(obs.normal_camera, view.palm_normal_camera) < 10.0  # the camera sees the palm: z out of it
    assert obs.plane_residual_m < 0.006 and obs.position_source == "depth"


@pytest.mark.sim
def test_rendered_ball_hiding_the_thumb_is_an_outlier(open_palm):
    view = open_palm["overview"]
    on_ball = view.mask("object")[tuple(np.rint(view.detection.keypoints_px[:, ::-1]).astype(int).T)]
    assert on_ball[[2, 3]].all()  # the scene really hides these two behind the ball
    obs = estimate_hand_pose(view.detection, view.frame)
    # Keypoint 3's depth lands on the ball 3 cm above the palm: an outlier. (Keypoint 2 sits at the
    # ball's rim, within a centimetre of the palm, and may stay.)
    height = (obs.keypoints_camera_m - obs.position_camera_m) @ obs.normal_camera
    assert height[3] > 0.02 and not obs.plane_inlier[3]
    assert np.all(np.abs(height[obs.plane_inlier]) < 0.015)
    # A loose bound: this view is oblique, 1.5 m away (D435 noise about 1 cm there), with the
    # thumb hidden; the accuracy script measures the normal error over many views.
    assert _deg(obs.normal_camera, view.palm_normal_camera) < 20.0
