import numpy as np
import pytest

from handoverkit.learning.dex_data.annotate import approach_tcp
from handoverkit.learning.dex_data.hold_test import MAX_PENETRATION_M, GraspWorld, tcp_to_base
from handoverkit.learning.dex_data.taxonomy import taxonomy
from handoverkit.sim.objects import ObjectModel, ObjectPart

pytestmark = pytest.mark.sim

SPHERE = ObjectModel(name="sphere-6cm", category="sphere", source="test",
                     parts=(ObjectPart(name="b", geom_type="sphere", size_m=(0.03,)),), mass_kg=0.1, rgba=(1, 0, 0, 1))


def _pose(depth_m: float):
    return tcp_to_base(*approach_tcp(np.array([0.03, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), depth_m, 0.0))


def test_large_wrap_holds_a_6cm_sphere():
    world = GraspWorld(SPHERE)
    wrap = taxonomy("large-wrap")
    res = world.try_grasp(*_pose(0.02), wrap.initial, wrap.final)
    assert res.success and res.reason == "held"
    assert res.fingers_in_contact >= 3
    assert res.penetration_m <= MAX_PENETRATION_M
    assert np.all(np.isfinite(res.q_final_rad)) and res.q_final_rad[5] > wrap.initial[5]  # index flexed


def test_open_fingers_do_not_hold():
    world = GraspWorld(SPHERE)
    open_q = np.zeros(20)
    res = world.try_grasp(*_pose(0.03), open_q, open_q)
    assert not res.success and res.reason == "no-contact"
    world.place(*_pose(0.03), open_q)  # the hold test alone: the palm pushes, nothing holds
    assert world.hold(hold_s=0.5).startswith("slipped")


def test_deep_initial_penetration_is_rejected_and_recorded():
    world = GraspWorld(SPHERE)
    wrap = taxonomy("large-wrap")
    res = world.try_grasp(*_pose(0.06), wrap.initial, wrap.final)  # palm 3 cm inside the sphere
    assert not res.success and res.reason == "penetration"
    assert res.penetration_m > MAX_PENETRATION_M
