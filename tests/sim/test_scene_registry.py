"""Walk the registries: every scene loads, steps one simulated second sanely and renders."""
import numpy as np
import pytest

from handoverkit.core.errors import SceneError
from handoverkit.sim.arms import ARMS
from handoverkit.sim.config import GiverConfig, HoldType, SceneConfig
from handoverkit.sim.effectors import EFFECTORS
from handoverkit.sim.objects import OBJECTS
from handoverkit.sim.scene import TABLE_TOP_M, build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld

pytestmark = pytest.mark.sim


def _step_sanely(world: SimWorld, seconds: float) -> None:
    q_home = world.data.qpos[world.arm_qpos].copy()
    for _ in range(int(seconds / world.dt)):
        world.apply_joint_servo(q_home)
        world.step()  # raises SimulationError on NaN or exploding velocities
    assert np.all(np.isfinite(world.data.qpos))
    assert np.abs(world.data.qvel).max() < 50.0
    pen = [-world.data.contact[i].dist for i in range(world.data.ncon)]
    assert max(pen, default=0.0) < 0.01, "a contact penetrates more than 1 cm"
    # The arm holds its home pose while nothing touches it.
    assert np.abs(world.data.qpos[world.arm_qpos] - q_home).max() < 0.05


@pytest.mark.parametrize("name", SCENES.names())
def test_registered_scene_steps_and_renders(name):
    world = SimWorld(build_scene(SCENES.get(name)), seed=0)
    _step_sanely(world, 1.0)
    # The object is still where the scene put it: in the giver's hand or on the table.
    assert world.data.xpos[world.object_body][2] > TABLE_TOP_M, "the object fell"
    for cam in world.scene.cameras:
        frame, seg = world.render(cam.mount.name, segmentation=True)
        assert frame.rgb.shape == (cam.intrinsics.height_px, cam.intrinsics.width_px, 3)
        assert frame.rgb.std() > 5, f"camera {cam.mount.name} renders a blank image"
        assert (frame.depth_m > 0).mean() > 0.3
        assert (seg >= 0).any()
    cam = world.scene.cameras[0].mount.name
    np.testing.assert_array_equal(world.render_rgb(cam), world.render(cam, noise=False)[0].rgb)  # the video's frame
    world.close()


@pytest.mark.parametrize("arm", ARMS.names())
@pytest.mark.parametrize("effector", EFFECTORS.names())
def test_every_arm_takes_every_effector(arm, effector):
    world = SimWorld(build_scene(SceneConfig(arm=arm, effector=effector, object="golf-ball")), seed=0)
    _step_sanely(world, 1.0)
    # The object stays in the giver's grasp while the robot stands still.
    assert world.robot_holds_object() is False
    world.close()


@pytest.mark.parametrize("hold", list(HoldType))
def test_every_object_in_every_hold_loads_or_is_refused_clearly(hold):
    loaded = 0
    for name in OBJECTS:
        try:
            world = SimWorld(build_scene(SceneConfig(object=name, cameras=(), giver=GiverConfig(hold=hold))), seed=0)
        except SceneError as exc:
            assert "intersects" in str(exc)
            continue
        loaded += 1
        offered = world.data.xpos[world.object_body].copy()
        for _ in range(250):
            world.step()
        assert np.all(np.isfinite(world.data.qpos))
        # The grip holds the object where it was offered; an open palm holds the soft-handover
        # seed's objects (an unbalanced hammer may well roll off a flat hand).
        if hold is not HoldType.OPEN_PALM or OBJECTS.get(name).source == "soft-handover table I":
            assert np.linalg.norm(world.data.xpos[world.object_body] - offered) < 0.02, name
    # Large objects cannot be pinched or wrapped by one adult hand: those are refused above.
    assert loaded >= 0.75 * len(OBJECTS)
