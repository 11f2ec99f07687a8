import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, TooFewPointsError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, euler_xyz_to_quat
from handoverkit.core.observations import OrientedBox, PointCloud
from handoverkit.perception.box import BoxStabilityMonitor, StabilityConfig, box_on_hand_plane
from handoverkit.perception.hand_pose import estimate_hand_pose
from handoverkit.perception.object_mask import InstanceMask, algorithm1_object_mask, cube_region, object_cloud


def _box_surface(extent, n=3000, seed=0):
    """Points on the five visible faces of a box resting on z = 0 (the bottom face is on the palm)."""
    rng = np.random.default_rng(seed)
    p = rng.uniform(-0.5, 0.5, (n, 3)) * extent
    face = rng.integers(0, 5, n)
    axis, side = np.array([0, 0, 1, 1, 2])[face], np.array([-1, 1, -1, 1, 1])[face]
    p[np.arange(n), axis] = side * extent[axis] / 2
    return p + [0, 0, extent[2] / 2]


@pytest.mark.parametrize("method", ["plane-pca", "open3d"])
def test_box_on_a_tilted_hand_plane(method):
    extent = np.array([0.12, 0.05, 0.03])
    T_cam_hand = Pose(position_m=(0.05, -0.02, 0.7), quat_wxyz=tuple(euler_xyz_to_quat(2.6, 0.3, 0.2)))
    yaw = Pose(position_m=(0.01, 0.02, 0), quat_wxyz=tuple(axis_angle_to_quat([0, 0, 1], np.radians(35))))
    local = _box_surface(extent) @ yaw.rotation.T + yaw.position_m  # in the hand frame, turned 35 deg in the plane
    cloud = PointCloud(points_m=local, frame="cam").transformed(T_cam_hand, "cam")
    box = box_on_hand_plane(cloud, T_cam_hand, method=method)
    assert isinstance(box, OrientedBox) and box.frame == "cam"
    np.testing.assert_allclose(box.extent_m, extent, atol=0.002)
    R_true = T_cam_hand.rotation @ yaw.rotation
    assert abs(box.R_frame_box[:, 0] @ R_true[:, 0]) > np.cos(np.radians(1.0))
    np.testing.assert_allclose(box.R_frame_box[:, 2], T_cam_hand.rotation[:, 2], atol=1e-9)  # side on the plane
    np.testing.assert_allclose(box.center_m, T_cam_hand.rotation @ [0.01, 0.02, 0.015] + T_cam_hand.position_m, atol=0.002)
    assert box.contains(cloud.points_m, margin_m=1e-9).all()


def test_too_few_or_degenerate_points():
    T = Pose(position_m=(0, 0, 0))
    with pytest.raises(TooFewPointsError, match="at least 10"):
        box_on_hand_plane(PointCloud(points_m=np.zeros((5, 3)), frame="c"), T)
    line = np.column_stack([np.linspace(0, 1, 20), np.zeros(20), np.linspace(0, 1, 20)])
    with pytest.raises(TooFewPointsError, match="degenerate"):
        box_on_hand_plane(PointCloud(points_m=line, frame="c"), T)
    with pytest.raises(ConfigError, match="accepted"):
        box_on_hand_plane(PointCloud(points_m=_box_surface(np.ones(3)), frame="c"), T, method="aabb")


def _box(center, extent=(0.05, 0.04, 0.03)):
    return OrientedBox(center_m=center, R_frame_box=np.eye(3), extent_m=extent, frame="cam")


def test_stability_monitor():
    rng = np.random.default_rng(0)
    mon = BoxStabilityMonitor(StabilityConfig(window=5, max_position_change_m=0.01, max_volume_change=0.2))
    flags = [mon.update(_box([0, 0, 0.7] + rng.normal(0, 0.001, 3))) for _ in range(6)]
    assert flags == [False] * 4 + [True, True]
    assert not mon.update(_box([0.03, 0, 0.7]))  # the hand moved 3 cm
    flags = [mon.update(_box([0.03, 0, 0.7])) for _ in range(5)]
    assert flags == [False] * 3 + [True, True]  # stable again once the window holds only the new place
    assert not mon.update(_box([0.03, 0, 0.7], extent=(0.08, 0.04, 0.03)))  # volume jumped by 60 %
    mon.update(None)
    assert not mon.is_stable
    with pytest.raises(ConfigError):
        StabilityConfig(window=1)


@pytest.mark.sim
def test_rendered_golf_ball_box(open_palm):
    view = open_palm["front"]
    hand = estimate_hand_pose(view.detection, view.frame)
    region = cube_region(hand, view.frame.intrinsics)
    mask = algorithm1_object_mask([InstanceMask(mask=view.mask("object"), label="sports ball")],
                                  view.detection.keypoints_px, region, view.frame.depth_m.shape)
    box = box_on_hand_plane(object_cloud(view.frame, mask, hand), hand.T_camera_hand)
    # The camera sees the ball's upper half only, so the box is about a diameter wide (4.27 cm)
    # and at most that tall; its centre lies within 2 cm of the ball's centre.
    T = view.frame.T_world_camera
    ball = T.inverse().compose(view.ball_pose).position_m
    assert np.all((box.extent_m > 0.02) & (box.extent_m < 0.065))
    assert np.linalg.norm(box.center_m - ball) < 0.02
    np.testing.assert_allclose(box.R_frame_box[:, 2], hand.normal_camera, atol=1e-9)


def test_stability_monitor_on_the_running_median_ignores_single_outliers_but_not_a_move():
    cfg = StabilityConfig(window=5, max_position_change_m=0.01, max_volume_change=0.2, median_of=3)
    raw, smoothed = BoxStabilityMonitor(StabilityConfig(window=5)), BoxStabilityMonitor(cfg)
    seq = [_box([0, 0, 0.7], extent=(0.09, 0.04, 0.03) if k % 4 == 2 else (0.05, 0.04, 0.03)) for k in range(12)]
    assert not any([raw.update(b) for b in seq])  # one 80 % volume outlier in every 4 frames
    flags = [smoothed.update(b) for b in seq]
    assert flags[:6] == [False] * 6 and all(flags[6:])  # 3 to fill the median, 5 smoothed boxes: never sees it
    assert smoothed.smoothed_box is not None
    np.testing.assert_allclose(smoothed.smoothed_box.extent_m, (0.05, 0.04, 0.03))  # the outliers' extents are out-voted
    flags = [smoothed.update(_box([0.05, 0, 0.7])) for _ in range(4)]
    assert not any(flags[1:])  # it really moved 5 cm: unstable once the median moves (a frame later)
    with pytest.raises(ConfigError):
        StabilityConfig(median_of=0)


def test_completion_deepens_the_box_away_from_the_camera_but_not_through_the_palm():
    """A ball seen from above the palm: only its top cap is visible."""
    rng = np.random.default_rng(1)
    r, centre = 0.03, np.array([0.0, 0.0, 0.5])  # camera frame: the camera at the origin looks along +z
    d = rng.normal(size=(4000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    cap = centre + r * d[d[:, 2] < -0.3]  # the part facing the camera
    palm = Pose(position_m=(0.0, 0.0, 0.5 + r), quat_wxyz=(0.0, 1.0, 0.0, 0.0))  # z toward the camera
    cloud = PointCloud(points_m=cap, frame="cam")
    seed_box = box_on_hand_plane(cloud, palm)
    done = box_on_hand_plane(cloud, palm, complete_hidden_side=True)
    assert np.linalg.norm(seed_box.center_m - centre) > 0.015  # too close to the camera
    assert np.linalg.norm(done.center_m - centre) < 0.004
    assert done.extent_m[2] == pytest.approx(done.extent_m[1], abs=1e-9)
    # the palm 1 cm under the ball's middle: the completed box stops at it
    high_palm = Pose(position_m=(0.0, 0.0, 0.51), quat_wxyz=(0.0, 1.0, 0.0, 0.0))
    near = cloud.select(cloud.points_m[:, 2] < 0.51)
    box = box_on_hand_plane(near, high_palm, complete_hidden_side=True)
    assert box.center_m[2] + box.extent_m[2] / 2 == pytest.approx(0.51, abs=1e-9)


def test_stability_monitor_for_thin_objects_steady_sides_and_missing_frames():
    # a marker whose 1.2 cm height reads 0.9 or 1.2 cm: a third in volume, 3 mm in its side
    seq = [_box([0, 0, 0.7], extent=(0.12, 0.02, 0.012 if k % 2 else 0.009)) for k in range(8)]
    strict = BoxStabilityMonitor(StabilityConfig(window=5))
    assert not any(strict.update(b) for b in seq)
    mon = BoxStabilityMonitor(StabilityConfig(window=5, max_extent_change_m=0.005, missing_frames=1))
    flags = []
    for k, b in enumerate(seq):
        flags.append(mon.update(b))
        if k == 2:
            assert not mon.update(None)  # one frame without a box: the count goes on
    assert flags[:4] == [False] * 4 and all(flags[4:])
    mon.update(None)
    mon.update(None)  # two in a row: the window restarts
    assert not mon.update(seq[0])
    with pytest.raises(ConfigError):
        StabilityConfig(missing_frames=-1)
