"""The spine's motion clock on the fake robot: a move keeps its peak speed after a yield."""
from __future__ import annotations

import numpy as np
import pytest

from handoverkit.control.handover import Motion, PolicyReport, SpineConfig
from handoverkit.control.motion import MIN_JERK_PEAK_RATIO
from handoverkit.control.robots.fake import FakeRobot
from handoverkit.core.geometry import Pose


def _peak_speed_mps(robot: FakeRobot, motion: Motion) -> float:
    speeds, last = [], np.asarray(robot.tool_pose().position_m)
    while True:
        motion.clock_s += robot.control_period_s
        robot.tick()
        arrived = motion.follow()
        now = np.asarray(robot.tool_pose().position_m)
        speeds.append(float(np.linalg.norm(now - last)) / robot.control_period_s)
        last = now
        if arrived:
            return max(speeds)


def test_a_move_runs_at_the_peak_speed_it_was_started_with():
    robot = FakeRobot()
    motion = Motion(robot, SpineConfig(), PolicyReport())
    goal = Pose(position_m=(0.6, 0.0, 0.4), quat_wxyz=robot.tool_pose().quat_wxyz)
    motion.start(goal, 0.12)
    assert _peak_speed_mps(robot, motion) == pytest.approx(0.12, rel=0.02)


def test_a_move_rebased_after_a_yield_keeps_its_peak_speed():
    robot = FakeRobot()
    motion = Motion(robot, SpineConfig(), PolicyReport())
    q = robot.tool_pose().quat_wxyz
    motion.start(Pose(position_m=(0.7, 0.0, 0.4), quat_wxyz=q), 0.12)
    robot.track_tool(Pose(position_m=(0.45, 0.05, 0.4), quat_wxyz=q))  # pushed aside while yielding
    motion.rebase()
    length = np.linalg.norm(np.subtract(motion.move.goal.position_m, motion.move.start.position_m))
    assert MIN_JERK_PEAK_RATIO * length / motion.move.duration_s == pytest.approx(0.12, rel=1e-6)
    assert _peak_speed_mps(robot, motion) == pytest.approx(0.12, rel=0.02)
