"""BagRobot: a bag written here played through the Robot interface, one control period at a time;
and the robot file's [bag] table and camera topics."""
import numpy as np
import pytest
from rosbag_writer import BagWriter
from test_config import VALID

from handoverkit.control.robots.bag import FIXED_TOOL_POSE, BagRobot
from handoverkit.control.robots.base import IKSolution, ImpedanceGains
from handoverkit.control.robots.config import parse_robot_file
from handoverkit.core.camera import CameraIntrinsics
from handoverkit.core.effector import EffectorInfo, EffectorKind, SetClosure
from handoverkit.core.errors import ConfigError, SensorError, UnknownNameError
from handoverkit.core.geometry import Pose
from handoverkit.sensors.bag_stream import BagCamera, BagStream, BagTopics

S = 10**9
K = CameraIntrinsics(width_px=32, height_px=24, fx_px=40.0, fy_px=40.0, cx_px=15.5, cy_px=11.5)
JAW = EffectorInfo(name="jaw", kind=EffectorKind.PARALLEL_JAW, max_aperture_m=0.08)
TOOL = Pose(position_m=(0.5, 0.1, 0.3), quat_wxyz=(0.0, 1.0, 0.0, 0.0))


def _bag(tmp_path, kind="mcap"):
    """1 s of a 10 Hz camera, 100 Hz joints (a ramp on joint a) and wrench, tf with a moving tool."""
    w = BagWriter(kind)
    w.tf("/tf_static", 0, [("base", "camera_optical", Pose(position_m=(1.0, 0.0, 0.5)))])
    for k in range(11):
        t = S + k * S // 10
        w.image("/cam/image_raw", t, np.full((24, 32, 3), k, np.uint8), "rgb8")
        w.camera_info("/cam/camera_info", t, K)
    for k in range(101):
        t = S + k * S // 100
        w.joint_state("/joint_states", t, ["a", "b", "finger"], np.array([0.01 * k, -1.0, 0.04]))
        w.wrench("/ft", t, (0.0, 0.0, 5.0 if k >= 50 else 1.0), frame_id="base")
        tool = Pose(position_m=(0.5, 0.1, 0.3 + 0.001 * k), quat_wxyz=TOOL.quat_wxyz)
        w.tf("/tf", t, [("base", "tcp", tool)])
    return w.write(tmp_path / ("b.bag" if kind == "ros1" else "b"))


TOPICS = BagTopics(cameras=(BagCamera(name="front", topic="/cam/image_raw"),), joint_states="/joint_states",
                   joint_names=("a", "b"), wrench="/ft", tf=True, tool_frame="tcp")


def test_the_robot_reads_each_topics_nearest_earlier_message_each_period(tmp_path):
    robot = BagRobot(BagStream(_bag(tmp_path), TOPICS), effector=JAW, control_period_s=0.01)
    try:
        assert robot.time_s == pytest.approx(1.0) and robot.camera_names() == ("front",)
        np.testing.assert_allclose(robot.home_joints_rad, [0.0, -1.0])  # the joints when the replay starts
        for _ in range(25):
            robot.tick()
        assert robot.time_s == pytest.approx(1.25)
        assert robot.camera("front").read().rgb[0, 0, 0] == 2  # the 1.2 s image, not the 1.3 s one
        np.testing.assert_allclose(robot.joint_positions_rad(), [0.25, -1.0])
        assert robot.tool_pose().position_m[2] == pytest.approx(0.325)
        robot.set_wrist_tare(robot.raw_wrist_force_n())
        for _ in range(30):
            robot.tick()
        np.testing.assert_allclose(robot.wrist_wrench().force_n, [0.0, 0.0, 4.0])
        assert robot.contact_force_n() == pytest.approx(4.0)
        # commands change nothing of what the bag says; the hand reports its last command
        robot.command_effector(SetClosure(closure=1.0))
        assert robot.track_tool(TOOL) and robot.effector_state().jaw_width_m == 0.0
        robot.set_impedance(TOOL, ImpedanceGains())
        robot.servo_joints(np.zeros(2))
        np.testing.assert_allclose(robot.joint_positions_rad(), [0.55, -1.0])
        # no kinematic model: within the reach at the seed, beyond it not
        assert robot.solve_ik(TOOL, np.ones(2)).converged
        assert not robot.solve_ik(Pose(position_m=(2.0, 0.0, 0.0)), np.ones(2)).converged
        with pytest.raises(UnknownNameError, match="unknown camera 'wrist'; accepted: front"):
            robot.camera("wrist")
        while not robot.finished:
            robot.tick()
        assert robot.time_s == pytest.approx(2.0, abs=0.011)
    finally:
        robot.close()


class _TwoJoints:
    lower_rad, upper_rad, home_rad = np.full(3, -1.0), np.full(3, 1.0), np.zeros(3)

    def forward(self, q_rad):
        return Pose(position_m=(float(q_rad[0]), 0.0, 0.0))

    def solve(self, pose, q_seed_rad, *, max_iters=300, tol_pos_m=1e-3):
        return IKSolution(q_rad=np.zeros(3), position_error_m=0.0, rotation_error_rad=0.0, converged=True)


def test_a_kinematic_model_gives_ik_and_the_tool_pose_from_the_joints(tmp_path):
    bag = _bag(tmp_path, "ros1")
    topics = BagTopics(cameras=TOPICS.cameras, joint_states="/joint_states")  # every joint, in message order
    robot = BagRobot(BagStream(bag, topics), effector=JAW, kinematics=_TwoJoints())
    for _ in range(10):
        robot.tick()
    assert robot.tool_pose().position_m == pytest.approx((0.1, 0.0, 0.0))  # forward kinematics of joint a
    assert robot.solve_ik(Pose(position_m=(5.0, 0.0, 0.0)), np.ones(3)).converged  # the model's answer
    assert len(robot.joint_positions_rad()) == 3 and robot.joint_limits_rad[0][0] == -1.0
    robot.close()
    robot = BagRobot(BagStream(bag, BagTopics(cameras=TOPICS.cameras)), effector=JAW)  # no joints, no tf
    assert robot.tool_pose() == FIXED_TOOL_POSE and len(robot.joint_positions_rad()) == 7
    robot.close()
    with pytest.raises(SensorError, match="no joint 'elbow' in its first 100 messages; its joints: a, b, finger"):
        BagRobot(BagStream(bag, BagTopics(cameras=TOPICS.cameras, joint_states="/joint_states",
                                          joint_names=("a", "elbow"))), effector=JAW)


# test_config's robot file with its front camera only in bags, and a [bag] table
def test_split_joint_publishers_and_nan_readings_keep_the_last_good_value(tmp_path):
    """An arm and its gripper publishing on one topic, a joint reporting NaN, a NaN wrench."""
    w = BagWriter("db3")
    w.image("/cam/image_raw", S, np.zeros((24, 32, 3), np.uint8), "rgb8")
    w.camera_info("/cam/camera_info", S, K)
    w.joint_state("/joint_states", S + 1, ["finger"], np.array([0.04]))
    w.joint_state("/joint_states", S + 2, ["a", "b"], np.array([0.1, 0.2]))
    w.joint_state("/joint_states", S + 3, ["finger"], np.array([0.03]))
    w.joint_state("/joint_states", S + 4, ["a", "b"], np.array([np.nan, 0.3]))
    w.wrench("/ft", S + 1, (0.0, 0.0, 2.0), frame_id="base")
    w.wrench("/ft", S + 5, (np.nan, 0.0, 9.0), frame_id="base")
    w.image("/cam/image_raw", 2 * S, np.zeros((24, 32, 3), np.uint8), "rgb8")
    bag = w.write(tmp_path / "split")
    topics = BagTopics(cameras=TOPICS.cameras, joint_states="/joint_states", joint_names=("a", "b"), wrench="/ft")
    robot = BagRobot(BagStream(bag, topics), effector=JAW)
    robot.tick()
    np.testing.assert_allclose(robot.joint_positions_rad(), [0.1, 0.3])  # a's NaN kept its 0.1
    np.testing.assert_allclose(robot.raw_wrist_force_n(), [0.0, 0.0, 2.0])  # the NaN wrench kept the last good one
    robot.close()
    # without names: the first message's joints (the gripper's), and the arm model's joints by home
    robot = BagRobot(BagStream(bag, BagTopics(cameras=TOPICS.cameras, joint_states="/joint_states")), effector=JAW,
                     kinematics=_TwoJoints())
    robot.tick()
    assert robot.stream.joint_positions_rad().tolist() == [0.03] and robot.joint_positions_rad().tolist() == [0.0] * 3
    robot.close()


ROBOT_FILE = VALID.replace('serial = "123456789012"\nwidth = 848\nheight = 480\nfps = 15\n',
                           'topic = "/front/color/image_raw"\ndepth_topic = "/front/aligned_depth_to_color/image_raw"\n')
ROBOT_FILE = ROBOT_FILE.replace("[limits]", """[bag]
joint_states = "/franka/joint_states"
joint_names = ["panda_joint1", "panda_joint2"]
wrench = "/franka/wrench"
tf = false

[limits]""")


def test_the_robot_file_names_the_bag_topics_of_its_sensors():
    c = parse_robot_file(ROBOT_FILE)
    assert c.bag is not None and [cam.name for cam in c.bag.cameras] == ["front"]  # the wrist camera is in no bag
    front = c.bag.cameras[0]
    assert front.depth_topic.endswith("aligned_depth_to_color/image_raw") and front.info_topic is None
    assert front.T_base_camera.position_m == (1.2, 0.0, 0.6)  # its calibration poses it without tf
    assert (c.bag.joint_states, c.bag.joint_names, c.bag.wrench, c.bag.tf) == (
        "/franka/joint_states", ("panda_joint1", "panda_joint2"), "/franka/wrench", False)
    assert c.cameras[0].serial == ""  # a camera only in bags needs no serial
    no_topics = ROBOT_FILE.replace('topic = "/front/color/image_raw"\n', 'serial = "1"\n')
    no_topics = no_topics.replace('depth_topic = "/front/aligned_depth_to_color/image_raw"\n', "")
    assert parse_robot_file(no_topics[:no_topics.index("[bag]")] + no_topics[no_topics.index("[limits]"):]).bag is None


@pytest.mark.parametrize("old, new, expected", [
    ('tf = false', 'tf = "yes"', "robot.toml: bag.tf: expected true or false"),
    ('wrench = "/franka/wrench"', 'wrench = 3', "robot.toml: bag.wrench: expected a string, got 3"),
    ('joint_names = ["panda_joint1", "panda_joint2"]', 'joint_names = "panda_joint1"', "bag.joint_names: expected a list"),
    ('tf = false', 'tf = false\nscan = "/scan"', "robot.toml: bag.scan: unknown key; accepted here: joint_names, tf, "
                                                  "joint_states, wrench, laser, base_frame, tool_frame"),
    ('topic = "/front/color/image_raw"\n', '', "cameras[0].serial: missing"),
    ('topic = "/front/color/image_raw"\ndepth_topic = "/front/aligned_depth_to_color/image_raw"\n', 'serial = "1"\n',
     "robot.toml: cameras: [bag] needs at least one [[cameras]] table with a topic"),
    ('tf = false', 'tf = false\ntool_frame = "tcp"', "robot.toml: bag: a tool frame is looked up in tf"),
])
def test_a_bad_bag_table_is_one_line_naming_the_field(old, new, expected):
    assert old in ROBOT_FILE
    with pytest.raises(ConfigError) as e:
        parse_robot_file(ROBOT_FILE.replace(old, new, 1))
    assert expected in str(e.value) and "\n" not in str(e.value)
