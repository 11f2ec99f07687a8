"""The soft hand's second synergy through the robot boundary: SetPinch, and what the robot reports."""
import numpy as np
import pytest

from handoverkit.control.robots.sim import SimRobot
from handoverkit.core.effector import SetClosure, SetPinch
from handoverkit.core.errors import ConfigError
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld

pytestmark = pytest.mark.sim


def _robot(effector: str) -> SimRobot:
    return SimRobot(SimWorld(build_scene(SceneConfig(effector=effector, object="tennis-ball", cameras=())), seed=0))


def test_a_hand_with_a_pinch_synergy_reports_where_it_pinches():
    info = _robot("soft-hand-19").effector
    assert info.pinch_point_tool_m is not None
    # the pinch point lies in front of the palm, below the tool point along the approach
    assert 0.0 < info.pinch_point_tool_m[2] < info.pinch_reach_m < 0.05
    assert _robot("soft-hand").effector.pinch_point_tool_m is None


def test_set_pinch_drives_the_pinch_tendon_only_and_a_free_pinch_reads_as_empty():
    robot = _robot("soft-hand-19")
    w = robot._world
    robot.command_effector(SetPinch(closure=1.0))
    pinch = w.model.actuator("ee/pinch").id
    synergy = w.model.actuator("ee/synergy").id
    assert w.data.ctrl[pinch] > 0 and w.data.ctrl[synergy] == 0
    q = w.data.qpos[w.arm_qpos].copy()
    for _ in range(int(1.5 / w.dt)):
        w.apply_joint_servo(q)
        w.step()
    state = robot.effector_state()
    # thumb and index reach their free-air pinch (nothing between them); the other fingers stay open
    assert min(state.joint_closures) > 0.9
    mf = w.data.qpos[w.model.jnt_qposadr[w.model.joint("ee/mf_j1").id]]
    assert abs(mf) < 0.05
    robot.command_effector(SetClosure(closure=0.0))
    assert w.data.ctrl[pinch] == 0


def test_set_pinch_on_a_hand_without_one_is_a_clear_error():
    with pytest.raises(ConfigError, match="no pinch synergy"):
        _robot("soft-hand").command_effector(SetPinch(closure=0.5))
    with pytest.raises(ConfigError, match=r"\[0, 1\]"):
        SetPinch(closure=1.5)
    assert np.isfinite(_robot("soft-hand-19").effector.pinch_reach_m)
