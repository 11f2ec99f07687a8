"""The giver's holds: a box held by one end in the fingers, and a giver who lets go only when pulled."""
from dataclasses import replace

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.sim.config import GiverConfig, HoldType
from handoverkit.sim.giver import GRIP_SLIDE_M, LAID_GRIP_CLEARANCE_M, GripFeel, grip_point_palm_m, object_in_palm
from handoverkit.sim.objects import OBJECTS
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import compose
from handoverkit.sim.world import GiverState, SimWorld

pytestmark = pytest.mark.sim  # the hand's kinematics come from its MuJoCo model


@pytest.mark.parametrize("hold", [HoldType.PINCH, HoldType.MULTI_FINGER])
def test_a_box_held_by_one_end_points_its_long_side_out_past_the_fingers(hold):
    lo, hi = OBJECTS.get("side-box-long").bounds_m  # 6 x 9 x 20 cm: only the 6 cm side fits a jaw
    p, R = object_in_palm(hold, (lo, hi), lay_flat=True)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    in_palm = corners @ R.T + p
    extent = in_palm.max(axis=0) - in_palm.min(axis=0)
    # palm frame: fingers along +z, palm normal -y, thumb +x
    assert extent[2] == pytest.approx(0.20) and extent[1] == pytest.approx(0.09) and extent[0] == pytest.approx(0.06)
    assert np.isclose(np.linalg.det(R), 1.0)
    g = np.array(grip_point_palm_m(hold))
    assert in_palm[:, 2].min() == pytest.approx(g[2] - 0.02)  # 2 cm of it in the grip, the rest free
    assert in_palm[:, 1].max() == pytest.approx(-LAID_GRIP_CLEARANCE_M)  # clear of the palm


def test_every_one_side_box_is_held_by_one_end_without_intersecting_the_hand():
    for name in ("side-box-long", "side-box-thin", "side-box-wide", "clamps"):
        for hold in ("pinch", "multi-finger"):
            base = compose("pinch-banana", object=name, hold=hold)
            build_scene(replace(base, giver=replace(base.giver, lay_flat=True)))  # raises on an intersection


def test_release_pull_is_validated():
    with pytest.raises(ConfigError, match="release_pull_n"):
        GiverConfig(release_pull_n=-1.0)


def test_a_giver_who_waits_for_a_pull_feels_none_while_alone():
    base = compose("pinch-banana")
    world = SimWorld(build_scene(replace(base, giver=replace(base.giver, release_pull_n=2.0))))
    for _ in range(300):
        world.step()
    assert world.giver_state is GiverState.HOLDING and world._grip_force_n() is not None
    assert world.grip_feel.tug_n() < 0.01 and world.grip_feel.slide_m() < 1e-4 and not world.grip_feel.pulled(2.0)


def test_a_tug_or_a_slide_is_felt_and_a_slow_drift_is_not():
    feel = GripFeel()
    for k in range(500):  # 1 s of a slow drift: 1 N/s and 5 mm/s
        feel.update(np.array([0.0, 0.0, 0.5 + 0.002 * k]), np.array([0.0, 0.00001 * k, 0.1]), 0.002)
    assert not feel.pulled(2.0)
    tugged = GripFeel()
    for k in range(100):  # a sharp pull: 20 N/s
        tugged.update(np.array([0.04 * k, 0.0, 0.5]), np.zeros(3), 0.002)
    assert tugged.tug_n() >= 2.0 and tugged.pulled(2.0)
    slid = GripFeel()
    for k in range(300):  # drawn out of the fingers at 3 cm/s, with next to no force
        slid.update(np.zeros(3), np.array([0.0, 0.0, 0.00006 * k]), 0.002)
    assert slid.slide_m() >= GRIP_SLIDE_M and slid.pulled(2.0)


def test_a_released_hand_withdraws_but_holds_still_while_a_finger_is_caught(monkeypatch):
    world = SimWorld(build_scene(compose("pinch-banana")))
    world.step()
    world._release()
    start = world.data.mocap_pos[world.giver_mocap].copy()
    monkeypatch.setattr(world, "human_contact_force_n", lambda: 25.0)  # the robot presses the hand
    for _ in range(400):  # 0.8 s: past the fingers' opening, into the withdrawal
        world.step()
    assert float(abs(world.data.mocap_pos[world.giver_mocap] - start).max()) < 1e-9
    monkeypatch.setattr(world, "human_contact_force_n", lambda: 0.0)  # freed
    for _ in range(100):
        world.step()
    assert float(abs(world.data.mocap_pos[world.giver_mocap] - start).max()) > 0.005


def test_a_grip_point_with_lay_flat_is_where_the_fingers_close_on_the_turned_object():
    lo, hi = OBJECTS.get("side-box-long").bounds_m
    grip = (0.0, 0.0, float(hi[2]) - 0.01)  # 1 cm from the box's top end
    p, R = object_in_palm(HoldType.PINCH, (lo, hi), lay_flat=True, grip_point_m=grip)
    _, R_laid = object_in_palm(HoldType.PINCH, (lo, hi), lay_flat=True)
    assert np.allclose(R, R_laid)  # turned as without a grip point: long side along the fingers
    assert np.allclose(p + R @ np.array(grip), grip_point_palm_m(HoldType.PINCH))
