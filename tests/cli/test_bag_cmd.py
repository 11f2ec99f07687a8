"""`handoverkit replay BAG ...` and `handoverkit perceive --bag BAG ...`: topics mapped by flags or by
the robot file, a report, and one-line errors for what a real bag gets wrong."""
import json

import numpy as np
import pytest
from rosbag_writer import SCENES, BagWriter, S, render_scene, scene_bag

from handoverkit.cli.main import main
from handoverkit.core.camera import CameraIntrinsics

K = CameraIntrinsics(width_px=32, height_px=24, fx_px=40.0, fy_px=40.0, cx_px=15.5, cy_px=11.5)
ROBOT_FILE = """\
backend = "franka"
address = "127.0.0.9"

[effector]
name = "soft-hand"
kind = "soft"
max_aperture_m = 0.12

[[cameras]]
name = "palm-kinect"
topic = "/palm-kinect/color/image_raw"
depth_topic = "/palm-kinect/depth/image_raw"
[cameras.T_base_camera]   # not used: the poses come from tf
position_m = [0.0, 0.0, 1.0]
quat_wxyz = [1, 0, 0, 0]

[bag]
joint_states = "/joint_states"
joint_names = ["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5", "panda_joint6",
               "panda_joint7"]
wrench = "/ft"
tf = true
base_frame = "panda_link0"

[task]
goal_position_m = [0.4, 0.3, 0.3]
goal_radius_m = 0.1
"""


@pytest.mark.sim
def test_replay_and_perceive_a_bag_with_the_topics_named_by_the_robot_file(tmp_path, capsys):
    scene = "open-palm-tennis-ball"
    frames, q = render_scene(scene, SCENES[scene])
    bag = scene_bag(tmp_path, "db3", frames, q)
    robot = tmp_path / "robot.toml"
    robot.write_text(ROBOT_FILE)
    out, rec = tmp_path / "report", tmp_path / "rec"
    assert main(["replay", str(bag), "--policy", "soft-open-palm", "--robot", str(robot), "--out", str(out),
                 "--record", str(rec), "--max-s", "1.2"]) == 0
    printed = capsys.readouterr().out
    assert "nearest earlier message" in printed and "planned at" in printed and f"report: {out}" in printed
    report = (out / "report.md").read_text()
    assert "camera `palm-kinect` | colour `/palm-kinect/color/image_raw`" in report and "Planned at" in report
    # the Panda's kinematics (backend franka) answered the plan's IK: the recording holds its answers
    meta = json.loads((rec / "robot.json").read_text())
    assert meta["ik"] and all(call["converged"] for call in meta["ik"][:1]) and meta["source_bag"] == str(bag)
    assert main(["replay", str(rec)]) == 0
    assert "equal to the last digit" in capsys.readouterr().out
    assert main(["perceive", "--bag", str(bag), "--robot", str(robot), "--camera", "palm-kinect", "--index", "3",
                 "--out", str(tmp_path / "p")]) == 0
    found = json.loads((tmp_path / "p" / "db3_palm-kinect_0003_perception.json").read_text())
    assert found["ok"] and found["source"] == str(bag)


def _small_bag(tmp_path, encoding="rgb8", info=True, kind="db3"):
    w = BagWriter(kind)
    pixels = np.zeros((24, 32), np.uint16) if encoding == "16UC1" else np.zeros((24, 32, 3), np.uint8)
    for k in range(3):
        w.image("/cam/image_raw", S + k * S // 10, pixels, encoding)
        if info:
            w.camera_info("/cam/camera_info", S + k * S // 10, K)
    return w.write(tmp_path / (f"b_{encoding}_{info}.bag" if kind == "ros1" else f"b_{encoding}_{info}"))


@pytest.mark.parametrize("make, args, expected", [
    (lambda p: _small_bag(p), ["--policy", "fed-hanet-mv", "--camera", "front=/nope"],
     "has no camera 'front' image topic /nope; its topics: /cam/camera_info (sensor_msgs/msg/CameraInfo), "
     "/cam/image_raw (sensor_msgs/msg/Image)"),
    (lambda p: _small_bag(p, "16UC1"), ["--policy", "fed-hanet-mv", "--camera", "front=/cam/image_raw"],
     "unknown colour image encoding '16UC1'"),
    (lambda p: _small_bag(p, info=False, kind="ros1"), ["--policy", "fed-hanet-mv", "--camera", "front=/cam/image_raw"],
     "holds no sensor_msgs/CameraInfo topic: camera 'front' (/cam/image_raw) needs its intrinsics"),
    (lambda p: _small_bag(p), ["--camera", "front=/cam/image_raw"], "replaying a bag needs --policy NAME; pipelines:"),
    (lambda p: _small_bag(p), ["--policy", "oracle-parallel-jaw", "--camera", "front=/cam/image_raw"],
     "reads the simulator's ground truth"),
    (lambda p: _small_bag(p), ["--policy", "fed-hanet-mv"], "a bag needs at least one camera: --camera NAME=/topic"),
    (lambda p: _small_bag(p), ["--policy", "fed-hanet-mv", "--camera", "front=/cam/image_raw,depht=/d"],
     "unknown option 'depht=/d'; accepted: info=..., depth=..., frame=..."),
    (lambda p: _small_bag(p), ["--policy", "fed-hanet-mv", "--camera", "front=/cam/image_raw", "--mcap", "x.mcap"],
     "for a bag, write one with --record DIR"),
    (lambda p: (p / "broken.mcap").write_bytes(b"\x89MCAP0\r\n not really") and p / "broken.mcap",
     ["--policy", "fed-hanet-mv", "--camera", "front=/cam/image_raw"], "is not a ROS 1 bag or ROS 2 bag folder"),
])
def test_replaying_a_bad_bag_is_one_line(tmp_path, capsys, make, args, expected):
    bag = make(tmp_path)
    assert main(["replay", str(bag), *args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and len(err.splitlines()) == 1, err
    assert "Traceback" not in err


def test_perceive_a_bag_needs_a_camera_and_a_time_it_holds(tmp_path, capsys):
    bag = _small_bag(tmp_path)
    for args, expected in ((["--bag", str(bag)], "a bag needs at least one camera"),
                           (["--bag", str(bag), "--camera", "c=/cam/image_raw", "--at", "-0.5"],
                            "--at -0.5: the first frame with its depth and camera info is at 0.000 s"),
                           (["--bag", str(bag), "--camera", "c=/cam/image_raw", "--index", "7"],
                            "/cam/image_raw holds 3 messages; index 7 is past its last"),
                           (["--bag", str(bag), "--scene", "pinch-banana"], "exactly one of --scene NAME")):
        assert main(["perceive", *args, "--out", str(tmp_path / "out")]) == 2
        err = capsys.readouterr().err.strip()
        assert expected in err and len(err.splitlines()) == 1, err
