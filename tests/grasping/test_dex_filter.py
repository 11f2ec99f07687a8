"""The dexterous seed's grasp selection: the approach filter, the sort by score, and the hand model's
signed distance (checked against the simulated hand, whose geometry it must mirror)."""
import mujoco
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.grasping.dex_filter import (
    DexGrasp,
    approach_allowed,
    collides_with_hand,
    filter_and_sort,
    hand_clearance_m,
)
from handoverkit.grasping.dex_hand_model import hand_shape, signed_distance
from handoverkit.sim.effectors.dexterous import build

LINKS = [f"{p}_{link}" for p, links in (("th", ("meta", "prox", "tip")),) + tuple(
    (f, ("prox", "mid", "tip")) for f in ("ff", "mf", "rf", "lf")) for link in links]


def _grasp(approach, score=0.5, position=(0.5, 0.0, 1.0)):
    z = np.asarray(approach, float) / np.linalg.norm(approach)
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return DexGrasp(taxonomy="large-wrap", score=score, position_m=np.asarray(position, float), rotation=R,
                    joints_rad=np.zeros(20), point_m=np.asarray(position, float))


def test_the_approach_filter_drops_grasps_coming_from_the_givers_side():
    toward_robot = np.array([-1.0, 0.0, 0.0])  # frontal giver at +x
    assert not approach_allowed([-1.0, 0.0, 0.0], toward_robot)  # the hand starts between giver and object
    assert not approach_allowed([-np.cos(np.radians(80)), np.sin(np.radians(80)), 0.0], toward_robot)  # 80 deg
    assert approach_allowed([-np.cos(np.radians(86)), np.sin(np.radians(86)), 0.0], toward_robot)  # 86 deg
    assert approach_allowed([0.0, 1.0, 0.0], toward_robot) and approach_allowed([1.0, 0.0, 0.0], toward_robot)
    with pytest.raises(ConfigError):
        approach_allowed([0.0, 0.0, 0.0], toward_robot)


def test_filter_and_sort_keeps_the_robot_side_by_score():
    grasps = [_grasp([1.0, 0, 0], 0.2), _grasp([-1.0, 0, 0], 0.99), _grasp([0, 1.0, 0], 0.7), _grasp([0, 0, -1.0], 0.5)]
    kept = filter_and_sort(grasps, [-1.0, 0.0, 0.0])
    assert [g.score for g in kept] == [0.7, 0.5, 0.2]
    assert filter_and_sort(grasps, [-1.0, 0.0, 0.0], min_angle_deg=0.0)[0].score == 0.99
    with pytest.raises(ConfigError):
        filter_and_sort(grasps, [-1.0, 0.0, 0.0], min_angle_deg=200.0)


@pytest.mark.sim
def test_the_hand_model_matches_the_simulated_hand_at_random_joints():
    m = build().compile()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    for _ in range(3):
        d.qpos[:] = rng.uniform(*m.jnt_range.T)
        mujoco.mj_kinematics(m, d)
        site = m.site("tcp").id
        R_t, p_t = d.site_xmat[site].reshape(3, 3), d.site_xpos[site]
        shape = hand_shape(d.qpos.copy())
        for k, name in enumerate(LINKS):
            g = m.geom(name).id
            R, c, (radius, half) = d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g], m.geom_size[g][:2]
            ends = sorted([tuple(np.round(R_t.T @ (c + s * half * R[:, 2] - p_t), 6)) for s in (-1, 1)])
            mine = sorted([tuple(np.round(shape.capsule_a_m[k], 6)), tuple(np.round(shape.capsule_b_m[k], 6))])
            assert np.allclose(ends, mine, atol=1e-6), name
            assert shape.capsule_radius_m[k] == pytest.approx(radius)
        palm = m.geom("palm").id
        assert np.allclose(R_t.T @ (d.geom_xpos[palm] - p_t), shape.palm_center_m, atol=1e-9)
        assert np.allclose(m.geom_size[palm], shape.palm_half_m)


def test_the_signed_distance_is_negative_inside_and_exact_outside():
    shape = hand_shape(np.zeros(20))
    tip = shape.capsule_b_m[LINKS.index("mf_tip")]
    r = shape.capsule_radius_m[LINKS.index("mf_tip")]
    axis = (shape.capsule_b_m - shape.capsule_a_m)[LINKS.index("mf_tip")]
    beyond = tip + 0.02 * axis / np.linalg.norm(axis)  # 2 cm past the fingertip's cap centre
    assert signed_distance(shape, [beyond])[0] == pytest.approx(0.02 - r, abs=1e-9)
    assert signed_distance(shape, [shape.palm_center_m])[0] == pytest.approx(-shape.palm_half_m.min())
    with pytest.raises(ConfigError):
        hand_shape(np.zeros(19))


def test_the_collision_check_finds_a_giver_hand_in_the_palm_and_not_far_away():
    g = _grasp([1.0, 0.0, 0.0])
    palm_world = g.position_m + g.rotation @ hand_shape(np.zeros(20)).palm_center_m
    assert collides_with_hand(g, palm_world[None])
    far = g.position_m + np.array([0.3, 0.0, 0.0])
    assert not collides_with_hand(g, far[None]) and hand_clearance_m(g, far[None]) == float("inf")
    assert not collides_with_hand(g, np.zeros((0, 3)))
    # 1 cm clear of the palm's back: clear with a 5 mm margin, not with a 2 cm one
    back = g.position_m + g.rotation @ (hand_shape(np.zeros(20)).palm_center_m - np.array([0, 0, 0.0125 + 0.01]))
    assert not collides_with_hand(g, back[None], margin_m=0.005)
    assert collides_with_hand(g, back[None], margin_m=0.02)


def test_the_approach_sweep_finds_a_finger_that_passes_through_the_object():
    from handoverkit.grasping.dex_filter import sweep_penetration_m

    grasp = _grasp([1.0, 0.0, 0.0], position=(0.5, 0.0, 1.0))  # the hand moves along +x
    shape = hand_shape(np.zeros(20))
    # A tip of the flat hand, put back in the world: at the grasp it lies ahead of the palm.
    tip = grasp.position_m + grasp.rotation @ shape.capsule_b_m[shape.capsule_names.index("mf_2")]
    wall = tip + np.array([-0.04, 0.0, 0.0]) + np.stack(np.meshgrid([0.0], np.linspace(-0.01, 0.01, 5),
                                                                     np.linspace(-0.01, 0.01, 5)), -1).reshape(-1, 3)
    # The finger sweeps 4 cm into a wall of points that it ends beyond: caught while still 2 cm short.
    assert sweep_penetration_m(grasp, wall, np.zeros(20), travel_m=0.15, start_m=0.02) > 0.005
    # Points the hand never reaches on its way, and no points at all: clear.
    far = wall + np.array([0.0, 0.3, 0.0])
    assert sweep_penetration_m(grasp, far, np.zeros(20), travel_m=0.15) == 0.0
    assert sweep_penetration_m(grasp, np.zeros((0, 3)), np.zeros(20), travel_m=0.15) == 0.0
    with pytest.raises(ConfigError):
        sweep_penetration_m(grasp, wall, np.zeros(20), travel_m=0.01, start_m=0.02)


def test_the_unseen_side_of_an_object_lies_behind_its_points_along_the_camera_rays():
    from handoverkit.grasping.dex_filter import with_shadow

    seen = np.array([[0.5, 0.0, 1.0], [0.5, 0.1, 1.0]])
    solid = with_shadow(seen, viewpoint_m=[0.5, 0.0, 2.0], depth_m=0.03)
    assert len(solid) == 2 + 2 * 3 and np.allclose(solid[:2], seen)
    below = solid[2::2]  # behind the first point: straight down from a camera above it
    assert np.allclose(below[:, :2], [0.5, 0.0]) and np.allclose(np.sort(below[:, 2]), [0.97, 0.98, 0.99])
    assert len(with_shadow(seen, [0.5, 0.0, 2.0], depth_m=0.0)) == 2
