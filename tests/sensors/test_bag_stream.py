"""Bags written here with rosbags' writers (ROS 2 .db3 and .mcap, ROS 1 .bag) read back as RGB-D
frames, joint states, wrenches, tf poses and scans, nearest earlier message first; and the
one-line errors for what a real bag gets wrong."""
from pathlib import Path

import numpy as np
import pytest
from rosbag_writer import KINDS, BagWriter

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.core.errors import ConfigError, SensorError
from handoverkit.core.geometry import Pose
from handoverkit.sensors.bag_file import is_bag
from handoverkit.sensors.bag_stream import BagCamera, BagStream, BagTopics

W, H = 40, 30
K = CameraIntrinsics(width_px=W, height_px=H, fx_px=50.0, fy_px=50.0, cx_px=19.5, cy_px=14.5)
S = 10**9
# the camera 1 m in front of the base, 0.5 m up, looking back along -x (optical z), image down = -z
T_BASE_CAMERA = Pose(position_m=(1.0, 0.0, 0.5), quat_wxyz=(0.5, -0.5, -0.5, 0.5))
CAMERA = BagCamera(name="front", topic="/cam/color/image_raw", depth_topic="/cam/depth/image_raw")


def _rgb(k: int) -> np.ndarray:
    img = np.zeros((H, W, 3), np.uint8)
    img[..., 0], img[..., 1], img[..., 2] = 10 * k, 100, 200  # R, G, B
    return img


def _bag(tmp_path: Path, kind: str, n: int = 4, **extra) -> Path:
    """n frames 0.1 s apart from 1 s on, each topic at its own time: colour at t, depth 2 ms later,
    info at t, joints and wrench 5 ms later; static tf at 0.5 s."""
    w = BagWriter(kind)
    half_turn_z = Pose(position_m=(0.0, 0.0, 1.0), quat_wxyz=(0.0, 0.0, 0.0, 1.0))
    w.tf("/tf_static", S // 2, [("base", "camera_optical", T_BASE_CAMERA), ("base", "ft", half_turn_z)])
    for k in range(n):
        t = S + k * S // 10
        w.image("/cam/color/image_raw", t, _rgb(k), "rgb8")
        depth = np.full((H, W), 800 + k, np.uint16)
        depth[0, :3] = 0  # no reading
        w.image("/cam/depth/image_raw", t + 2_000_000, depth, "16UC1")
        w.camera_info("/cam/color/camera_info", t, K)
        w.joint_state("/joint_states", t + 5_000_000, ["finger", "a", "b"], np.array([0.04, 1.0 + k, 2.0]))
        w.wrench("/ft", t + 5_000_000, (1.0, 2.0, 3.0 + k))
        w.laser("/scan", t, np.full(91, 2.0))
    for topic, msgtype, t, msg in extra.get("messages", []):
        w.add(topic, msgtype, t, msg)
    return w.write(tmp_path / ("r.bag" if kind == "ros1" else f"r_{kind}"))


def _topics(**kw) -> BagTopics:
    return BagTopics(cameras=(kw.pop("camera", CAMERA),), **kw)


@pytest.mark.parametrize("kind", KINDS)
def test_every_bag_kind_reads_as_frames_state_and_poses_nearest_earlier(tmp_path, kind):
    bag = _bag(tmp_path, kind)
    assert is_bag(bag)
    s = BagStream(bag, _topics(joint_states="/joint_states", joint_names=("a", "b"), wrench="/ft", laser="/scan",
                               tf=True))
    try:
        # the replay starts when colour, depth and info have all sent: the first depth, 2 ms after the first colour
        assert s.start_s == pytest.approx(1.002 - 0.5)
        f = s.frame("front")
        assert f.rgb.shape == (H, W, 3) and tuple(f.rgb[0, 0]) == (0, 100, 200)
        assert f.depth_m[5, 5] == pytest.approx(0.8) and f.depth_m[0, 0] == 0.0
        assert f.intrinsics == K
        np.testing.assert_allclose(f.T_world_camera.position_m, T_BASE_CAMERA.position_m, atol=1e-9)
        assert s.joint_positions_rad() is None  # the joints come 5 ms after the colour
        s.advance_to(0.5 + 0.1 + 0.004)  # 1.104 s of bag time: colour 1 and depth 1 are in, joints 1 not yet
        f = s.frame("front")
        assert f.rgb[0, 0, 0] == 10 and f.depth_m[5, 5] == pytest.approx(0.801)
        assert f.metadata["index"] == 1 and f.metadata["depth_lag_s"] == pytest.approx(-0.002)
        np.testing.assert_allclose(s.joint_positions_rad(), [1.0, 2.0])  # joints 0, by name
        force, _ = s.wrench()
        np.testing.assert_allclose(force, [-1.0, -2.0, 3.0], atol=1e-9)  # ft is turned half about z in tf
        scan = s.laser_scan()
        assert scan.timestamp_s == pytest.approx(0.6) and np.isfinite(scan.ranges_m).all()
        s.advance_to(10.0)
        assert s.frame("front").rgb[0, 0, 0] == 30 and s.finished
    finally:
        s.close()


def _bag_with_images(tmp_path, images) -> Path:
    w = BagWriter("db3")
    for topic, add in images.items():
        add(w, topic)
    w.camera_info("/c/camera_info", S, K)
    return w.write(tmp_path / "enc")


def test_colour_encodings_padding_and_big_endian_depth(tmp_path):
    import cv2

    rgb = _rgb(3)
    rgb[2, 5] = (1, 2, 3)
    grey = rgb[..., 1]
    images = {
        "/c/rgb8": lambda w, t: w.image(t, S, rgb, "rgb8", pad=3),
        "/c/bgr8": lambda w, t: w.image(t, S, rgb[..., ::-1], "bgr8"),
        "/c/rgba8": lambda w, t: w.image(t, S, np.dstack([rgb, np.full((H, W), 9, np.uint8)]), "rgba8"),
        "/c/bgra8": lambda w, t: w.image(t, S, np.dstack([rgb[..., ::-1], np.full((H, W), 9, np.uint8)]), "bgra8"),
        "/c/mono8": lambda w, t: w.image(t, S, grey, "mono8"),
        "/c/png": lambda w, t: w.compressed(t, S, cv2.imencode(".png", rgb[..., ::-1])[1].tobytes(), "bgr8; png compressed bgr8"),
        "/c/jpeg": lambda w, t: w.compressed(t, S, cv2.imencode(".jpg", rgb[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 100])[1].tobytes(), "jpeg"),
        "/c/d16": lambda w, t: w.image(t, S, np.full((H, W), 1234, np.uint16), "16UC1", bigendian=True),
        "/c/d32": lambda w, t: w.image(t, S, np.array([[np.nan, np.inf, -1.0, 0.0, 1.5] * 8] * H, np.float32), "32FC1"),
        "/c/dpng": lambda w, t: w.compressed(t, S, b"\0" * 12 + cv2.imencode(".png", np.full((H, W), 700, np.uint16))[1].tobytes(),
                                             "16UC1; compressedDepth png"),
    }
    bag = _bag_with_images(tmp_path, images)
    for colour in ("/c/rgb8", "/c/bgr8", "/c/rgba8", "/c/bgra8", "/c/png"):
        s = BagStream(bag, _topics(camera=BagCamera(name="c", topic=colour, info_topic="/c/camera_info")))
        np.testing.assert_array_equal(s.frame("c").rgb, rgb, err_msg=colour)
        s.close()
    s = BagStream(bag, _topics(camera=BagCamera(name="c", topic="/c/jpeg", info_topic="/c/camera_info")))
    median = np.median(s.frame("c").rgb.reshape(-1, 3), axis=0)
    assert np.abs(median - (30, 100, 200)).max() <= 3  # lossy, but not channel-swapped (R 30, B 200)
    s.close()
    s = BagStream(bag, _topics(camera=BagCamera(name="c", topic="/c/mono8", info_topic="/c/camera_info")))
    np.testing.assert_array_equal(s.frame("c").rgb, np.dstack([grey] * 3))
    s.close()
    for depth, want in (("/c/d16", 1.234), ("/c/dpng", 0.7)):
        s = BagStream(bag, _topics(camera=BagCamera(name="c", topic="/c/rgb8", info_topic="/c/camera_info", depth_topic=depth)))
        np.testing.assert_allclose(s.frame("c").depth_m, want, rtol=1e-6, err_msg=depth)
        s.close()
    s = BagStream(bag, _topics(camera=BagCamera(name="c", topic="/c/rgb8", info_topic="/c/camera_info", depth_topic="/c/d32")))
    np.testing.assert_array_equal(s.frame("c").depth_m[0, :5], [0.0, 0.0, 0.0, 0.0, 1.5])  # NaN, inf, < 0: no reading
    s.close()


def test_an_image_at_another_size_than_its_calibration_gets_scaled_intrinsics(tmp_path):
    w = BagWriter("db3")
    w.image("/c/image_raw", S, np.zeros((2 * H, 2 * W, 3), np.uint8), "rgb8")
    w.camera_info("/c/camera_info", S, K)
    s = BagStream(w.write(tmp_path / "big"), _topics(camera=BagCamera(name="c", topic="/c/image_raw")))
    k = s.frame("c").intrinsics
    s.close()
    assert (k.width_px, k.height_px, k.fx_px) == (2 * W, 2 * H, 100.0) and k.cx_px == pytest.approx(39.5)


def _one_line(exc) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_errors_name_what_the_bag_holds_and_what_is_accepted(tmp_path):
    bag = _bag(tmp_path, "db3", n=1)
    with pytest.raises(SensorError, match=r"no camera 'front' image topic /nope; its topics: /cam/color/camera_info \(") as e:
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/nope")))
    assert "/joint_states (sensor_msgs/msg/JointState)" in _one_line(e)
    with pytest.raises(SensorError, match="holds sensor_msgs/msg/JointState, not sensor_msgs/Image or sensor_msgs/CompressedImage"):
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/joint_states")))
    with pytest.raises(SensorError, match="wrench topic /scan holds sensor_msgs/msg/LaserScan"):
        BagStream(bag, _topics(wrench="/scan"))
    # a depth image given as the colour: its encoding is named, and where it belongs
    with pytest.raises(SensorError, match=r"unknown colour image encoding '16UC1' \(16UC1 is a depth encoding.*"
                                          r"accepted: rgb8, bgr8, rgba8, bgra8, mono8") as e:
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/depth/image_raw", info_topic="/cam/color/camera_info")))
    _one_line(e)
    with pytest.raises(SensorError, match="unknown depth image encoding 'rgb8'.*accepted: 16UC1, mono16, 32FC1"):
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/color/image_raw", depth_topic="/cam/color/image_raw")))
    with pytest.raises(SensorError, match=r"no /cam/depth/camera_info beside /cam/depth/image_raw; give its camera info "
                                          r"with info=TOPIC \(CameraInfo topics there: /cam/color/camera_info\)"):
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/depth/image_raw")))
    junk = tmp_path / "junk.db3"
    junk.write_bytes(b"SQLite format 3\0 but not really")
    with pytest.raises(SensorError, match="is not a ROS 1 bag or ROS 2 bag folder that rosbags can read") as e:
        BagStream(junk, _topics())
    _one_line(e)
    with pytest.raises(SensorError, match="no such bag"):
        BagStream(tmp_path / "missing.mcap", _topics())
    with pytest.raises(ConfigError, match="camera name 'a' is given twice"):
        BagTopics(cameras=(BagCamera(name="a", topic="/x"), BagCamera(name="a", topic="/y")))


def test_a_bag_without_camera_info_or_tf_or_a_calibration_says_so(tmp_path):
    w = BagWriter("ros1")
    w.image("/cam/image_raw", S, _rgb(0), "bgr8")
    bag = w.write(tmp_path / "no_info.bag")
    with pytest.raises(SensorError, match=r"holds no sensor_msgs/CameraInfo topic: camera 'front' \(/cam/image_raw\) "
                                          r"needs its intrinsics; its topics: /cam/image_raw \(sensor_msgs/msg/Image\)"):
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/image_raw")))
    w = BagWriter("db3")
    w.image("/cam/image_raw", S, _rgb(0), "bgr8")
    w.camera_info("/cam/camera_info", S, K)
    bag = w.write(tmp_path / "no_tf")
    with pytest.raises(SensorError, match="holds no tf2_msgs/TFMessage topic"):
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/image_raw"), tf=True))
    s = BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/image_raw", T_base_camera=T_BASE_CAMERA)))
    assert s.frame("front").T_world_camera == T_BASE_CAMERA and not s.frame("front").depth_m.any()
    assert any("no depth topic" in n for n in s.notes) and any("calibration" in n for n in s.notes)
    s.close()


def test_uncalibrated_info_unregistered_depth_and_an_unknown_tf_frame_are_one_line_errors(tmp_path):
    w = BagWriter("db3")
    w.image("/cam/image_raw", S, _rgb(0), "rgb8", frame_id="elsewhere")
    w.image("/cam/depth", S, np.zeros((H // 2, W // 2), np.uint16), "16UC1")
    w.camera_info("/cam/camera_info", S, CameraIntrinsics(width_px=W, height_px=H, fx_px=1.0, fy_px=1.0, cx_px=0.0, cy_px=0.0))
    w.tf("/tf", S, [("base", "camera_optical", T_BASE_CAMERA)])
    uncal = w.T["sensor_msgs/msg/CameraInfo"](**{**w.messages[-2][3].__dict__, "k": np.zeros(9)})
    w.add("/zero/camera_info", "sensor_msgs/msg/CameraInfo", S, uncal)
    bag = w.write(tmp_path / "bad")
    with pytest.raises(SensorError, match="no calibration"):
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/image_raw", info_topic="/zero/camera_info")))
    with pytest.raises(SensorError, match=r"depth \(/cam/depth\) is 20x15 but colour \(/cam/image_raw\) is 40x30; give the depth registered"):
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/image_raw", depth_topic="/cam/depth")))
    with pytest.raises(SensorError, match="tf has no frame 'elsewhere'"):
        BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/image_raw"), tf=True, base_frame="base"))
    s = BagStream(bag, _topics(camera=BagCamera(name="front", topic="/cam/image_raw", frame_id="camera_optical"), tf=True))
    assert s.base_frame == "base" and s.frame("front").T_world_camera.position_m == pytest.approx(T_BASE_CAMERA.position_m)
    s.close()
