"""The simulated giver following a recorded motion (`--giver GIVER.json`)."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.core.giver_motion import GiverMotion
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES, compose
from handoverkit.sim.world import SimWorld


def _reach(forward_m=-0.2, up_m=-0.05, left_m=0.0):
    t = np.linspace(0.0, 1.0, 11)
    s = t * t * (3 - 2 * t)
    offsets = np.column_stack([forward_m * (1 - s), left_m * (1 - s), up_m * (1 - s)])
    return GiverMotion(times_s=tuple(t), offsets_m=tuple(map(tuple, offsets)), approach_start_s=0.0, hold_start_s=1.0)


@pytest.mark.sim
@pytest.mark.parametrize("scene, start_world", [
    ("pinch-banana", [0.2, 0.0, -0.05]),  # frontal: the giver's forward is -x
    ("lateral-pinch-marker", [0.0, 0.2, -0.05]),  # at the robot's left: forward is -y
])
def test_the_hand_and_its_object_start_where_the_motion_starts_and_end_at_the_offer(scene, start_world):
    still = SimWorld(build_scene(SCENES.get(scene)))
    offer = still.data.xpos[still.object_body].copy()  # where the scripted giver holds it
    still.close()
    world = SimWorld(build_scene(compose(scene, giver_motion=_reach())))
    try:
        np.testing.assert_allclose(world.data.xpos[world.object_body], offer + start_world, atol=0.01)
        q = world.data.qpos[world.arm_qpos].copy()
        while world.time_s < 1.5:
            world.apply_joint_servo(q)
            world.step()
        assert world.giver_holds_object()
        np.testing.assert_allclose(world.data.xpos[world.object_body], offer, atol=0.01)
    finally:
        world.close()


def test_a_motion_that_leaves_the_workspace_is_refused():
    with pytest.raises(ConfigError, match="below the lowest offer height"):
        compose("pinch-banana", giver_motion=_reach(up_m=-0.4))
    with pytest.raises(ConfigError, match="from the robot base"):
        compose("pinch-banana", giver_motion=_reach(forward_m=0.45))


def test_a_robot_to_human_scene_has_no_giver_to_move():
    with pytest.raises(ConfigError, match="has no giver"):
        compose("robot-to-human-hammer", giver_motion=_reach())
