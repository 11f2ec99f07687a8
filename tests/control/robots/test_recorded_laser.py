"""Recordings of robot-to-human episodes keep what those pipelines sense and plan: laser scans,
planned joint paths and the base pose, replayed in order."""
import numpy as np
import pytest

from handoverkit.control.robots.recorded import RecordedRobot, ReplayDivergedError, RobotRecorder
from handoverkit.control.robots.sim import SimRobot
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld

pytestmark = pytest.mark.sim


def test_scans_paths_and_base_pose_replay(tmp_path):
    world = SimWorld(build_scene(SCENES.get("robot-to-human-hammer")), seed=0)
    rec = RobotRecorder(SimRobot(world), tmp_path)
    scan = rec.laser_scan()
    q_goal = rec.home_joints_rad + 0.2
    path = rec.plan_joint_path(q_goal, time_budget_s=0.5)
    rec.tick()
    rec.close()
    world.close()
    replay = RecordedRobot(tmp_path)
    assert replay.has_laser()
    again = replay.laser_scan()
    assert np.array_equal(again.ranges_m, scan.ranges_m) and np.array_equal(again.angles_rad, scan.angles_rad)
    assert np.allclose(replay.plan_joint_path(q_goal), path)
    assert np.allclose(replay.base_pose().position_m, (0.0, 0.0, 0.75))
    with pytest.raises(ReplayDivergedError, match="laser"):
        replay.laser_scan()  # only one scan was taken
