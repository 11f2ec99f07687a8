"""Handover orientations: the rule (handle towards the receiver, vessels upright), the seed's median
quaternion, the 1-NN on affordance one-hots, the random baseline, and the observation files
(scaled and degenerate transforms: test_orientation_observations.py)."""
import math

import numpy as np
import pytest

from handoverkit.core.affordance import R2H_CATEGORIES, affordance_id
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, quat_multiply, quat_to_matrix, rotation_angle_rad
from handoverkit.grasping.orientation import (
    CATEGORY_AFFORDANCES,
    ObservationOrientation,
    affordance_onehot,
    giver_frame,
    mean_quaternion,
    median_quaternion,
    orientation_satisfies_rule,
    quaternion_distance,
    random_orientation,
    rule_checks,
    rule_orientation,
)
from handoverkit.grasping.orientation_data import (
    generate_observations,
    learn_orientations,
    nominal_orientation,
    read_observation,
)
from handoverkit.sim.objects import OBJECTS

TOOLS = ("hammer", "knife", "ladle", "mallet", "mug", "scissors", "scoop", "spatula", "spoon")
VESSELS = ("bottle", "bowl", "cup", "mug", "ladle")


def _deg(qa, qb) -> float:
    return math.degrees(rotation_angle_rad(quat_to_matrix(np.asarray(qa)), quat_to_matrix(np.asarray(qb))))


def _turn(q, axis, deg):
    return quat_multiply(axis_angle_to_quat(axis, math.radians(deg)), np.asarray(q))


def test_the_category_table_matches_the_simulated_objects():
    for name in OBJECTS.names():
        model = OBJECTS.get(name)
        if model.category in R2H_CATEGORIES:
            ids = {affordance_id(p.affordance.value) for p in model.parts if p.visible}
            assert CATEGORY_AFFORDANCES[model.category] == ids, name


def test_rule_puts_the_handle_towards_the_receiver_in_the_world():
    receiver = np.array([1.05, 0.6])
    frame = giver_frame(receiver, Pose(position_m=(0.0, 0.0, 0.75)))
    to_receiver = np.array([*(receiver / np.linalg.norm(receiver)), 0.0])
    for category in TOOLS:
        R_world_object = frame.T_world_giver.rotation @ quat_to_matrix(rule_orientation(CATEGORY_AFFORDANCES[category]))
        assert -R_world_object[:, 0] @ to_receiver > 0.999, category  # the handle (-x) points at the receiver
        assert R_world_object[:, 2] @ [0, 0, 1] > 0.999  # level, z up


def test_rule_checks_follow_the_affordances():
    assert rule_checks({1, 5}) == (True, False)  # a tool: handle only
    assert rule_checks({4, 7}) == (False, True)  # a cup: upright only
    assert rule_checks({1, 4}) == (True, True)  # a mug: upright with the handle towards the receiver
    assert rule_checks({1, 7}) == (False, True)  # a bottle's neck is no handle
    assert rule_checks({2}) == (True, False)  # a blade alone: the utility away from the receiver


@pytest.mark.parametrize("category", R2H_CATEGORIES)
def test_the_predicate_accepts_the_rule_and_rejects_what_breaks_it(category):
    q = rule_orientation(CATEGORY_AFFORDANCES[category])
    assert orientation_satisfies_rule(category, q) and orientation_satisfies_rule(category, quat_to_matrix(q))
    handle, upright = rule_checks(CATEGORY_AFFORDANCES[category])
    assert orientation_satisfies_rule(category, _turn(q, [0, 0, 1], 40))  # within 45 deg
    assert orientation_satisfies_rule(category, _turn(q, [0, 0, 1], 60)) == (not handle)  # a yaw only turns the handle
    assert orientation_satisfies_rule(category, _turn(q, [0, 1, 0], 60)) is False  # tilted: handle and opening leave
    assert orientation_satisfies_rule(category, _turn(q, [1, 0, 0], 180)) == (not upright)  # upside down
    assert orientation_satisfies_rule(category, _turn(q, [0, 0, 1], 60), tol_deg=65)


def test_predicate_errors():
    with pytest.raises(ConfigError, match="unknown category 'teapot'"):
        orientation_satisfies_rule("teapot", np.eye(3))
    with pytest.raises(ConfigError, match="3x3 rotation or"):
        orientation_satisfies_rule("cup", np.eye(2))


def test_median_and_mean_of_a_symmetric_set_are_its_centre_whatever_the_signs():
    q0 = nominal_orientation("knife")
    pairs = [(_turn(q0, axis, d), _turn(q0, axis, -d)) for axis in np.eye(3) for d in (8.0, 20.0)]
    quats = np.array([q for pair in pairs for q in pair])
    quats[::2] *= -1  # q and -q are one rotation
    for q in (median_quaternion(quats, restarts=20), mean_quaternion(quats)):
        assert _deg(q, q0) < 0.01 and q[0] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
    assert quaternion_distance(q0, -q0[None])[0] < 1e-12


def test_the_median_of_generated_observations_within_2_deg_of_their_known_centre(tmp_path):
    known = generate_observations(tmp_path, per_class=200, seed=3, classes=["hammer", "mug"], noise_deg=6, yaw_spread_deg=8)
    doc = learn_orientations(tmp_path, restarts=10)
    for name, q0 in known.items():
        entry = doc["classes"][name]
        assert entry["n_observations"] == 200 and entry["affordances"] == sorted(CATEGORY_AFFORDANCES[name])
        assert _deg(entry["quat_wxyz"], q0) < 2.0
        x, y, z, w = entry["quat_xyzw"]
        assert np.allclose([w, x, y, z], entry["quat_wxyz"])


@pytest.mark.parametrize("method", [median_quaternion, mean_quaternion])
def test_both_methods_reject_bad_input(method):
    with pytest.raises(ConfigError, match="N x 4"):
        method(np.zeros((3, 3)))
    with pytest.raises(ConfigError, match="zero length"):
        method(np.zeros((2, 4)))


def test_knn_picks_the_class_of_the_affordances_seen(tmp_path):
    classes = ["ladle", "mug", "spatula", "bottle", "cup"]
    generate_observations(tmp_path, per_class=5, seed=1, classes=classes)
    oo = ObservationOrientation.from_document(learn_orientations(tmp_path, restarts=5))
    doc_q = {c: oo.quats_wxyz[oo.classes.index(c)] for c in classes}
    assert oo.nearest_class({1, 4}) == "mug" and np.allclose(oo.orientation({1, 4}), doc_q["mug"])
    assert oo.nearest_class({1, 3, 4}) == "ladle"
    assert oo.nearest_class({1, 3, 4, 2}) == "ladle"  # a stray blade label: still the nearest
    assert oo.nearest_class({6, 1}) == "spatula" and oo.nearest_class({1, 7}) == "bottle"
    assert oo.nearest_class({4, 7}) == "cup"
    assert np.array_equal(affordance_onehot({0, 1, 7}), [1, 0, 0, 0, 0, 0, 1])


def test_the_shipped_orientations_cover_every_category_and_satisfy_the_rule():
    oo = ObservationOrientation.from_file()
    assert set(oo.classes) == set(R2H_CATEGORIES) and all(n == 20 for n in oo.n_observations)
    for c in oo.classes:
        assert orientation_satisfies_rule(c, oo.quats_wxyz[oo.classes.index(c)], tol_deg=30), c
    assert oo.nearest_class(CATEGORY_AFFORDANCES["spatula"]) == "spatula"


def test_a_bad_orientation_file_is_one_clear_error(tmp_path):
    bad = tmp_path / "o.json"
    bad.write_text("{")
    with pytest.raises(ConfigError, match="o.json: not JSON"):
        ObservationOrientation.from_file(bad)
    bad.write_text('{"format": "other"}')
    with pytest.raises(ConfigError, match="not a 'handoverkit-orientations/1' document"):
        ObservationOrientation.from_file(bad)
    with pytest.raises(ConfigError, match="cannot read"):
        ObservationOrientation.from_file(tmp_path / "none.json")


def test_random_orientations_are_uniform_on_so3():
    rng = np.random.default_rng(0)
    Rs = np.array([quat_to_matrix(random_orientation(rng)) for _ in range(4000)])
    assert np.abs(Rs.mean(axis=0)).max() < 0.05  # a uniform rotation's expected matrix is zero
    angles = np.degrees([rotation_angle_rad(np.eye(3), R) for R in Rs])
    # The angle of a uniform rotation has density (1 - cos a) / pi: its median solves a - sin a = pi / 2, 132.3 deg.
    assert abs(np.median(angles) - 132.3) < 3.0


def test_read_observation_checks_the_transform(tmp_path):
    T = np.eye(4)
    np.save(tmp_path / "ok.npy", T)
    obs = read_observation(tmp_path / "ok.npy")
    assert np.array_equal(obs.R_giver_object, np.eye(3)) and obs.singular_values == (1.0, 1.0, 1.0) and obs.off_rotation == 0
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    np.save(tmp_path / "mirror.npy", mirror)
    with pytest.raises(ConfigError, match="mirror.npy: .* a reflection, not a rotation .det = -1"):
        read_observation(tmp_path / "mirror.npy")
    bottom = np.eye(4)
    bottom[3, 0] = 0.5
    np.save(tmp_path / "bottom.npy", bottom)
    with pytest.raises(ConfigError, match="bottom row"):
        read_observation(tmp_path / "bottom.npy")
    nan = np.eye(4)
    nan[0, 3] = np.nan
    np.save(tmp_path / "nan.npy", nan)
    with pytest.raises(ConfigError, match="non-finite"):
        read_observation(tmp_path / "nan.npy")
    np.save(tmp_path / "shape.npy", np.eye(3))
    with pytest.raises(ConfigError, match=r"\(3, 3\) array"):
        read_observation(tmp_path / "shape.npy")
    np.savez(tmp_path / "arch.npz", a=np.eye(4))
    with pytest.raises(ConfigError, match="an .npz archive"):
        read_observation(tmp_path / "arch.npz")
