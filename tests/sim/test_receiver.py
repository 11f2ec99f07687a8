import mujoco
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, SceneError
from handoverkit.sim.receiver import Receiver, ReceiverConfig, add_receiver, offer_point_m


def _world(config: ReceiverConfig, *, with_box: bool = False):
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
    add_receiver(spec, config, object_body="box" if with_box else None)
    if with_box:
        box = spec.worldbody.add_body(name="box", pos=list(offer_point_m(config) + [0.02, 0.0, -0.03]))
        box.add_freejoint()
        box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.03, 0.03], mass=0.2)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, Receiver(model, data, config)


@pytest.mark.parametrize("hand", ["right", "left"])
@pytest.mark.sim
def test_builds_and_simulates_one_second(hand):
    model, data, rec = _world(ReceiverConfig(position_m=(1.2, 0.4), hand=hand))
    for _ in range(int(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert np.linalg.norm(rec.hand_position_m() - rec.reach_point_m()) < 0.01


@pytest.mark.sim
def test_legs_reach_the_floor_and_person_faces_origin():
    config = ReceiverConfig(position_m=(2.0, 0.0))
    model, data, _ = _world(config)
    assert np.cos(config.facing_yaw_rad) == pytest.approx(-1.0)
    for leg in ("receiver/leg_left", "receiver/leg_right"):
        g = model.geom(leg).id
        r = model.geom_size[g, 0]
        assert data.geom_xpos[g, 2] - model.geom_size[g, 1] - r == pytest.approx(0.0, abs=1e-9)
    # The offered hand is in front of the person, i.e. toward the origin.
    assert Receiver(model, data, config).reach_point_m()[0] < 2.0


@pytest.mark.sim
def test_hand_follows_mocap_target():
    model, data, rec = _world(ReceiverConfig(position_m=(1.2, 0.0)))
    goal = rec.target_m() + np.array([0.0, 0.2, 0.0])
    rec.set_target(data, goal)
    for _ in range(int(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.linalg.norm(rec.hand_position_m() - goal) < 0.03


@pytest.mark.sim
def test_update_moves_at_human_speed_toward_reachable_object():
    model, data, rec = _world(ReceiverConfig(position_m=(1.2, 0.0)))
    start = rec.target_m()
    obj = rec.reach_point_m() + np.array([-0.05, 0.1, 0.05])
    assert rec.is_within_reach(obj)
    rec.update(data, obj, 0.1)
    assert np.linalg.norm(rec.target_m() - start) == pytest.approx(0.05, abs=1e-9)
    for _ in range(20):
        rec.update(data, obj, 0.1)
    np.testing.assert_allclose(rec.target_m(), obj, atol=1e-9)
    far = rec.shoulder_m() + np.array([-2.0, 0.0, 0.0])
    for _ in range(20):
        rec.update(data, far, 0.1)  # out of reach: the hand goes back to rest
    np.testing.assert_allclose(rec.target_m(), rec.reach_point_m(), atol=1e-9)


@pytest.mark.sim
def test_reach():
    _, _, rec = _world(ReceiverConfig(position_m=(1.2, 0.3)))
    p = rec.reach_point_m()
    assert rec.is_within_reach(p)
    assert rec.is_within_reach(p + np.array([0.0, 0.0, 0.03]))
    assert not rec.is_within_reach(p + np.array([-2.0, 0.0, 0.0]))
    assert not rec.is_within_reach(p + np.array([0.0, 2.0, 0.0]))


@pytest.mark.parametrize("kwargs, field", [
    (dict(height_m=0.5), "height_m"),
    (dict(height_m=float("nan")), "height_m"),
    (dict(reach_m=2.0), "reach_m"),
    (dict(reach_m=0.0), "reach_m"),
    (dict(hand="both"), "hand"),
    (dict(position_m=(1.0,)), "position_m"),
    (dict(position_m=(float("inf"), 0.0)), "position_m"),
    (dict(position_m=(0.0, 0.0)), "yaw_rad"),
    (dict(yaw_rad=float("nan")), "yaw_rad"),
])
def test_bad_config_raises(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        ReceiverConfig(**kwargs)


@pytest.mark.sim
def test_missing_receiver_raises():
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(SceneError):
        Receiver(model, mujoco.MjData(model), ReceiverConfig())


@pytest.mark.sim
def test_grasp_welds_box_to_hand():
    model, data, rec = _world(ReceiverConfig(position_m=(1.2, 0.0)), with_box=True)
    box = model.body("box").id
    assert not rec.is_holding()
    with pytest.raises(SceneError):
        rec.grasp(model, data, "floor_body_that_does_not_exist")
    rec.grasp(model, data, "box")
    assert rec.is_holding(data)
    before = data.xpos[box].copy()
    for _ in range(50):
        mujoco.mj_step(model, data)
    assert np.linalg.norm(data.xpos[box] - before) < 0.005  # taken where it was, no jump or drop
    before = data.xpos[box].copy()
    shift = np.array([0.0, 0.15, 0.1])
    rec.set_target(data, rec.target_m() + shift)
    for _ in range(int(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.linalg.norm(data.xpos[box] - before - shift) < 0.03
    rec.release(data)
    assert not rec.is_holding(data)
    for _ in range(int(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert data.xpos[box, 2] < 0.1  # released, it falls to the floor


def _present(world, point_m, seconds: float) -> None:
    """Hold the object at a point, as a robot presenting it would, and let the person act."""
    adr = world.model.jnt_qposadr[world.model.body_jntadr[world.object_body]]
    world.robot_holds_object = lambda: True
    for _ in range(int(seconds / world.dt)):
        if not world.receiver_holds_object():
            world.data.qpos[adr:adr + 3] = point_m
            world.data.qvel[:] = 0.0
        world.step()


def _receiver_world():
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.scenes import SCENES
    from handoverkit.sim.world import SimWorld

    return SimWorld(build_scene(SCENES.get("robot-to-human-hammer")), seed=0)


@pytest.mark.sim
def test_the_receiver_takes_an_object_presented_within_reach():
    world = _receiver_world()
    forward = world.receiver.config.T_world_person.rotation[:, 0]
    point = world.receiver.shoulder_m() + 0.5 * forward - np.array([0.0, 0.0, 0.15])
    assert world.receiver.is_within_reach(point)
    _present(world, point, 2.0)
    assert world.receiver_holds_object()


@pytest.mark.sim
def test_the_receiver_ignores_an_object_out_of_reach():
    world = _receiver_world()
    point = world.receiver.shoulder_m() + np.array([-0.9, 0.0, -0.2])
    assert not world.receiver.is_within_reach(point)
    _present(world, point, 1.5)
    assert not world.receiver_holds_object()


@pytest.mark.sim
def test_the_laser_sees_the_receivers_legs_and_the_wrist_sensor_the_hand_weight():
    from handoverkit.sim.laser import points_to_world, scan_to_points

    world = _receiver_world()
    scan = world.laser_scan()
    pts = points_to_world(scan, scan_to_points(scan))
    person = np.array(world.receiver.config.position_m)
    near_person = np.linalg.norm(pts[:, :2] - person, axis=1) < 0.3
    assert near_person.sum() >= 5
    force, _ = world.wrist_wrench()
    assert 1.0 < np.linalg.norm(force) < 50.0
