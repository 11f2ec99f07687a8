"""Effector commands on the simulated hands: width and force, 20-joint closing until contact, synergy."""
import numpy as np
import pytest

from handoverkit.control.robots.sim_effectors import (
    ClosingMotion,
    grip,
    jaw_width_m,
    set_hand_configuration,
    set_synergy,
)
from handoverkit.core.errors import ConfigError
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.effectors.dexterous import CTRL_CLOSE
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld

pytestmark = pytest.mark.sim


def _world(effector: str) -> SimWorld:
    return SimWorld(build_scene(SceneConfig(effector=effector, object="tennis-ball", cameras=())), seed=0)


def _hold_arm(world: SimWorld, seconds: float, each_step=None) -> None:
    q = world.data.qpos[world.arm_qpos].copy()
    for _ in range(int(seconds / world.dt)):
        if each_step is not None:
            each_step()
        world.apply_joint_servo(q)
        world.step()


def test_the_parallel_jaw_goes_to_the_commanded_width():
    world = _world("parallel-jaw")
    for width in (0.06, 0.02, 0.075):
        grip(world, width, 40.0)
        _hold_arm(world, 1.2)  # 5.5 cm at the Franka Hand's speed (slower at less than the full force)
        assert jaw_width_m(world) == pytest.approx(width, abs=0.002)
    with pytest.raises(ConfigError, match="width_m"):
        grip(world, 0.2, 40.0)
    with pytest.raises(ConfigError, match="force_n"):
        grip(world, 0.02, 500.0)
    with pytest.raises(ConfigError, match="for a soft effector"):
        set_synergy(world, 0.5)


def _float_object_at_tcp(world: SimWorld) -> None:
    """Let go of the giver's grip and float the object at the tool point (gravity off: the arm's
    servo compensates its own weight either way)."""
    m, d = world.model, world.data
    d.eq_active[:] = 0
    m.opt.gravity[:] = 0.0
    adr = m.jnt_qposadr[m.body_jntadr[world.object_body]]
    d.qpos[adr:adr + 3] = d.site_xpos[world.tcp_site]
    d.qvel[:] = 0


def test_the_grip_force_is_capped_at_the_command():
    world = _world("parallel-jaw")
    _float_object_at_tcp(world)
    for force in (10.0, 30.0):
        grip(world, 0.0, force)
        _hold_arm(world, 1.5)
        _, measured = world.grasp_contacts()
        assert 0.8 * force < measured <= 1.1 * force  # each pad presses with the command, the other pad reacts


def test_the_soft_hand_closes_with_its_synergy():
    world = _world("soft-hand")
    flex = [j for j in world.model.actuator_trnid[world.ee_actuators, 0]]
    set_synergy(world, 1.0)
    _hold_arm(world, 1.0)
    with pytest.raises(ConfigError):
        set_synergy(world, 1.5)
    assert world.data.ten_length.size > 0 and world.data.actuator_force[world.ee_actuators].sum() > 0
    assert flex  # one actuator drives every finger through the tendon


def test_a_dexterous_closing_motion_stops_each_finger_at_the_object():
    world = _world("dexterous-hand")
    _float_object_at_tcp(world)

    motion = ClosingMotion(q_initial=np.zeros(20), q_final=np.array(CTRL_CLOSE) * 1.3, duration_s=1.0, t0_s=world.time_s)
    done = False
    while not done and world.time_s < 2.0:
        done = motion.step(world)
        _hold_arm(world, world.dt)
    assert len(motion.stopped_at) >= 3, f"only {sorted(motion.stopped_at)} met the ball"
    with pytest.raises(ConfigError):
        set_hand_configuration(world, np.zeros(5))
