"""PassThroughRobot forwards the whole Robot interface, so that a wrapper overrides only what it watches."""
import inspect

import numpy as np

from handoverkit.control.robots.base import Indicator, Robot
from handoverkit.control.robots.fake import FakeRobot
from handoverkit.control.robots.passthrough import PassThroughRobot
from handoverkit.core.effector import SetClosure
from handoverkit.core.geometry import Pose


def test_every_method_of_the_interface_is_forwarded_not_inherited():
    public = [n for n, _ in inspect.getmembers(Robot) if not n.startswith("_")]
    assert len(public) > 25
    inherited = [n for n in public if n not in vars(PassThroughRobot)]
    assert not inherited, f"PassThroughRobot would run Robot's own {inherited} instead of the inner robot's"
    PassThroughRobot(FakeRobot())  # nothing abstract is left


def test_calls_and_readings_go_to_the_inner_robot():
    inner = FakeRobot()
    inner.wrist_force = (0.0, 0.0, -3.0)
    robot = PassThroughRobot(inner)
    target = Pose(position_m=(0.3, 0.1, 0.5), quat_wxyz=(0.0, 1.0, 0.0, 0.0))
    assert robot.track_tool(target)
    robot.command_effector(SetClosure(closure=0.5))
    robot.show(Indicator.MOVING)
    robot.tick()
    assert robot.time_s == inner.time_s > 0 and robot.control_period_s == inner.control_period_s
    assert robot.tool_pose() == inner.tool_pose() == target
    assert np.allclose(robot.raw_wrist_force_n(), [0.0, 0.0, -3.0])
    assert robot.effector_state() == inner.effector_state() and robot.effector is inner.effector
    assert [m for _, m, _ in inner.commands][:2] == ["track_tool", "command_effector"]
    assert inner.indicators == [(0.0, Indicator.MOVING)]
    assert np.array_equal(robot.home_joints_rad, inner.home_joints_rad) and robot.name == inner.name
