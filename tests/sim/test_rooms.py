import dataclasses

import mujoco
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.laser import LaserScannerConfig, SimLaserScanner, points_to_world, scan_to_points
from handoverkit.sim.receiver import ReceiverConfig
from handoverkit.sim.rooms import (
    KINDS,
    ROOM_CLEARANCE_M,
    BinConfig,
    DoorFrameConfig,
    RoomConfig,
    TableConfig,
    WallConfig,
    random_room,
)
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import LASER_POSITION_M

RECEIVER = ReceiverConfig(position_m=(1.05, 0.1))


def _scan(room: RoomConfig, receiver: ReceiverConfig = RECEIVER):
    base = dataclasses.replace(SCENES.get("robot-to-human-hammer"), cameras=())
    built = build_scene(dataclasses.replace(base, receiver=receiver, room=room))
    data = mujoco.MjData(built.model)
    mujoco.mj_forward(built.model, data)
    scan = SimLaserScanner(built.model, LaserScannerConfig(position_m=LASER_POSITION_M, noise_sigma_m=0.0)).scan(data)
    return built.model, points_to_world(scan, scan_to_points(scan))[:, :2]


@pytest.mark.sim
def test_room_builds_and_the_laser_sees_its_furniture():
    table = TableConfig(center_m=(1.5, -1.2), size_m=(1.0, 0.6), leg_width_m=0.06)
    door = DoorFrameConfig(center_m=(2.3, 0.9), yaw_rad=0.3)
    room = RoomConfig(tables=(table,), doors=(door,), walls=(WallConfig(start_m=(3.0, -3.0), end_m=(3.0, 3.0)),),
                      bins=(BinConfig(center_m=(0.8, 0.6), radius_m=0.12),))
    model, pts = _scan(room)
    names = [model.geom(g).name for g in range(model.ngeom) if model.geom(g).name.startswith("room/")]
    assert len(names) == 5 + 3 + 1 + 1  # table top and 4 legs, 2 posts and a lintel, the wall, the bin
    assert all(model.geom(n).group[0] == 0 for n in names)  # where the laser looks
    near = lambda c, r: int(np.sum(np.linalg.norm(pts - c, axis=1) < r))  # noqa: E731
    seen_legs = sum(near(c, 0.06) > 0 for c in table.leg_centers_m())
    assert seen_legs >= 2
    assert all(near(c, 0.1) > 0 for c in door.post_centers_m())
    assert near(np.array([0.8, 0.6]), 0.14) >= 5
    assert np.sum(np.abs(pts[:, 0] - 2.95) < 0.02) > 50  # the wall's face
    # The receiver's legs are still there in front of it all.
    assert near(np.array(RECEIVER.position_m), 0.2) >= 10


@pytest.mark.sim
def test_bystander_and_chair_are_seen():
    bearing = lambda p: np.arctan2(p[1], p[0] - LASER_POSITION_M[0])  # noqa: E731
    for seed in range(20):  # a room whose bystander does not stand in the receiver's shadow
        room = random_room(np.random.default_rng(seed), RECEIVER, ["person", "chair"])
        if abs(bearing(room.people[0].position_m) - bearing(RECEIVER.position_m)) > 0.35:
            break
    assert room.kinds == ("chair", "person")
    model, pts = _scan(room)
    assert model.geom("room/person0/leg_left").group[0] == 0
    p = np.array(room.people[0].position_m)
    assert abs(bearing(p)) > 2.3 or np.sum(np.linalg.norm(pts - p, axis=1) < 0.2) >= 4
    assert any(np.min(np.linalg.norm(pts - c, axis=1)) < 0.04 for c in room.chairs[0].leg_centers_m())


@pytest.mark.parametrize("seed", range(6))
def test_random_rooms_are_valid_and_keep_clear_of_the_robot(seed):
    rng = np.random.default_rng(seed)
    rec = ReceiverConfig(position_m=tuple(rng.uniform([0.8, -0.4], [1.3, 0.4])), height_m=1.7)
    room = random_room(rng, rec, KINDS)
    assert set(room.kinds) <= set(KINDS) and len(room.kinds) >= 4
    for t in room.tables:
        assert np.min(np.linalg.norm(t.leg_centers_m(), axis=1)) >= ROOM_CLEARANCE_M
    s = np.array(LASER_POSITION_M)
    rr = np.linalg.norm(np.array(rec.position_m) - s)
    for person in room.people:  # bystanders stand farther from the scanner than the receiver
        assert np.linalg.norm(np.array(person.position_m) - s) >= rr + 0.6 - 1e-9
    for b in room.bins:  # occluders stand between the scanner and the receiver, below the table top
        assert b.height_m < 0.75 and np.linalg.norm(np.array(b.center_m) - s) < rr


def test_room_validation():
    with pytest.raises(ConfigError, match="from the robot base"):
        TableConfig(center_m=(0.8, 0.0))
    with pytest.raises(ConfigError, match="overlaps the robot's table"):
        BinConfig(center_m=(0.3, 0.0))
    with pytest.raises(ConfigError, match="bin height_m"):
        BinConfig(center_m=(1.0, 0.8), height_m=0.9)
    with pytest.raises(ConfigError, match="TableConfig"):
        RoomConfig(tables=(WallConfig(start_m=(3, 0), end_m=(3, 1)),))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="unknown clutter"):
        random_room(np.random.default_rng(0), RECEIVER, ["sofa"])
    with pytest.raises(ConfigError, match="RoomConfig"):
        SceneConfig(giver=None, receiver=RECEIVER, room="kitchen")  # type: ignore[arg-type]
    assert SceneConfig(giver=None, receiver=RECEIVER).room is None
