"""The kinematic FakeRobot: the whole Robot interface, exact tracking, scripted sensors, a record."""

import numpy as np
import pytest

from handoverkit.control.robots.base import ImpedanceGains, Indicator, Robot
from handoverkit.control.robots.fake import HOME_JOINTS_RAD, HOME_TOOL_POSE, FakeRobot
from handoverkit.control.sensing import HoldEstimator
from handoverkit.core.effector import EffectorKind, Grip, SetClosure, SetJoints
from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.geometry import Pose


def test_it_implements_every_abstract_method_of_the_robot_interface():
    assert not FakeRobot.__abstractmethods__ and isinstance(FakeRobot(), Robot)
    doc = (FakeRobot.__doc__ or "").lower()
    assert "fake" in doc and "for tests" in doc and "no physics" in doc


def test_the_clock_advances_one_control_period_a_tick():
    robot = FakeRobot()
    assert robot.time_s == 0.0 and robot.control_period_s == 0.002
    for _ in range(500):
        robot.tick()
    assert robot.time_s == pytest.approx(1.0, abs=1e-12)
    assert FakeRobot(control_period_s=0.01).control_period_s == 0.01
    with pytest.raises(ConfigError, match="control_period_s"):
        FakeRobot(control_period_s=0.0)


def test_the_tool_goes_exactly_where_it_is_sent_within_reach_and_stops_at_the_reach_beyond():
    robot = FakeRobot(reach_m=0.8)
    assert robot.tool_pose() == HOME_TOOL_POSE
    inside = Pose(position_m=(0.5, 0.2, 0.3), quat_wxyz=(1.0, 0.0, 0.0, 0.0))
    assert robot.track_tool(inside) is True and robot.tool_pose() == inside
    assert robot.track_tool(Pose(position_m=(1.6, 0.0, 0.0))) is False
    assert robot.tool_pose().position_m == pytest.approx((0.8, 0.0, 0.0))
    seed = np.full(7, 0.1)
    ik = robot.solve_ik(inside, seed)
    assert ik.converged and np.array_equal(ik.q_rad, seed)
    far = robot.solve_ik(Pose(position_m=(0.0, 0.0, 1.0)), seed)
    assert not far.converged and far.position_error_m == pytest.approx(0.2)
    robot.set_impedance(HOME_TOOL_POSE, ImpedanceGains())  # a compliant target is reached exactly too
    assert robot.tool_pose() == HOME_TOOL_POSE and robot.mode == "impedance"


def test_joints_are_servoed_and_a_joint_path_is_the_straight_line():
    robot = FakeRobot()
    assert np.array_equal(robot.joint_positions_rad(), HOME_JOINTS_RAD)
    lo, hi = robot.joint_limits_rad
    assert lo.shape == hi.shape == (7,) and np.all(lo < robot.home_joints_rad) and np.all(robot.home_joints_rad < hi)
    goal = np.zeros(7)
    path = robot.plan_joint_path(goal)
    assert path.shape == (2, 7) and np.array_equal(path[0], HOME_JOINTS_RAD) and np.array_equal(path[1], goal)
    robot.servo_joints(goal)
    assert np.array_equal(robot.joint_positions_rad(), goal) and robot.tool_pose() == HOME_TOOL_POSE


def test_the_jaw_closes_at_once_and_stops_on_a_held_object():
    robot = FakeRobot()
    robot.command_effector(SetClosure(closure=1.0))
    state = robot.effector_state()
    assert (state.command, state.closure, state.jaw_width_m) == (1.0, 1.0, 0.0)
    robot.holding = True
    state = robot.effector_state()
    assert state.closure == 0.6 and state.jaw_width_m == pytest.approx(0.032)
    robot.command_effector(Grip(width_m=0.06, force_n=20.0))
    assert robot.effector_state().command == pytest.approx(0.25)
    with pytest.raises(ConfigError, match="SetClosure and Grip"):
        robot.command_effector(SetJoints(q_rad=(0.0,) * 20))


@pytest.mark.parametrize("kind", [EffectorKind.PARALLEL_JAW, EffectorKind.SOFT])
def test_hold_sensing_reads_the_scripted_hold_from_the_hand_state(kind):
    robot = FakeRobot(kind=kind)
    robot.holding = lambda t: t < 0.2  # the object slips out at 0.2 s
    robot.command_effector(SetClosure(closure=1.0))
    hold = HoldEstimator(kind)
    beliefs = []
    for _ in range(200):
        beliefs.append(hold.update(robot.effector_state(), robot.time_s))
        robot.tick()
    assert beliefs[50] is True and beliefs[-1] is False
    with pytest.raises(ConfigError, match="takes SetClosure, got"):
        FakeRobot(kind=EffectorKind.SOFT).command_effector(Grip(width_m=0.02, force_n=10.0))


def test_the_hand_kinds_report_their_finger_joints():
    robot = FakeRobot(kind=EffectorKind.SOFT)
    robot.command_effector(SetClosure(closure=0.5))
    state = robot.effector_state()
    assert robot.effector.kind is EffectorKind.SOFT and state.jaw_width_m is None
    assert state.joint_closures == (0.5,) * 5 and state.joint_positions_rad == (0.75,) * 5


def test_scripted_forces_follow_the_clock_and_the_tare_is_subtracted():
    robot = FakeRobot()
    robot.contact_force = lambda t: 10.0 * t
    robot.wrist_force = lambda t: np.array([0.0, 0.0, 1.0 + t])
    for _ in range(100):
        robot.tick()
    assert robot.contact_force_n() == pytest.approx(2.0)
    robot.set_wrist_tare(robot.raw_wrist_force_n())
    robot.tick()
    assert robot.wrist_wrench().force_n == pytest.approx([0.0, 0.0, 0.002])
    assert np.array_equal(robot.wrist_wrench().torque_nm, np.zeros(3))
    robot.wrist_force = (1.0, 2.0)
    with pytest.raises(ConfigError, match="3-vector"):
        robot.raw_wrist_force_n()


class _Camera:
    name = "front"
    closed = False

    def read(self):
        raise NotImplementedError

    def close(self):
        self.closed = True


def test_cameras_are_the_ones_given_by_name():
    camera = _Camera()
    robot = FakeRobot(cameras={"front": camera})
    assert robot.camera_names() == ("front",) and robot.camera("front") is camera
    with pytest.raises(UnknownNameError, match="accepted: front"):
        robot.camera("wrist")
    assert FakeRobot().camera_names() == () and not FakeRobot().has_laser()
    robot.close()
    assert camera.closed and robot.closed


def test_every_command_and_indicator_is_recorded_with_its_time():
    robot = FakeRobot()
    robot.tick()
    pose = Pose(position_m=(0.4, 0.1, 0.4))
    robot.track_tool(pose)
    robot.show(Indicator.MOVING)
    robot.tick()
    robot.yield_to_contact()
    assert robot.mode == "yield"
    robot.stop()
    assert robot.mode == "servo"
    assert [(round(t, 6), m) for t, m, _ in robot.commands] == [(0.002, "track_tool"), (0.004, "yield_to_contact"),
                                                                (0.004, "stop")]
    assert robot.calls("track_tool") == [(0.002, (pose,))]
    assert robot.indicators == [(0.002, Indicator.MOVING)]
