"""Affordance-aware ICP: known poses recovered from full and partial noisy views, a symmetric
wrong minimum escaped by restarts, source selection, and the errors for too few points."""
import math

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, euler_xyz_to_quat, rotation_angle_rad
from handoverkit.perception.affordance_icp import (
    AffordanceICPConfig,
    affordance_icp,
    kabsch,
    present_labels,
    select_source,
)
from handoverkit.perception.affordance_models import GENERIC_UTILITY_LABEL, load_affordance_models

MODELS = load_affordance_models()
UP = AffordanceICPConfig(up_m=(0.0, 0.0, 1.0))


def _pose(yaw: float, roll: float = 0.0, pitch: float = 0.0, pos=(0.3, -0.2, 0.76)) -> Pose:
    return Pose(position_m=pos, quat_wxyz=tuple(euler_xyz_to_quat(roll, pitch, yaw)))


def _view(name: str, T: Pose, rng, *, camera=(0.62, -0.45, 1.35), noise_m: float = 0.0):
    """The model's points at pose T; with `camera`, only those facing it (a partial view)."""
    src = MODELS[name]
    P = T.transform_points(src.points_m)
    facing = np.einsum("ij,ij->i", src.normals @ T.rotation.T, np.asarray(camera) - P) > 0
    P, L = P[facing], src.labels[facing]
    return P + rng.normal(0.0, noise_m, size=P.shape), L


def _errors(est, T: Pose) -> tuple[float, float]:
    t = float(np.linalg.norm(np.subtract(est.T_frame_object.position_m, T.position_m)))
    return t, math.degrees(rotation_angle_rad(est.T_frame_object.rotation, T.rotation))


def test_kabsch_recovers_a_rigid_transform():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(50, 3))
    T = _pose(1.0, 0.4, -0.3)
    R, t = kabsch(src, T.transform_points(src))
    assert np.allclose(R, T.rotation, atol=1e-9) and np.allclose(t, T.position_m, atol=1e-9)


@pytest.mark.parametrize("name", ["hammer", "spatula", "mug"])
def test_known_pose_of_a_full_cloud_within_1cm_and_5deg(name):
    T = _pose(2.3, 0.3, -0.2)
    P = T.transform_points(MODELS[name].points_m)
    est = affordance_icp(P, MODELS[name].labels, MODELS[name])  # no vertical hint: a tilted pose too
    t_err, r_err = _errors(est, T)
    assert t_err < 0.01 and r_err < 5.0, (t_err, r_err)
    assert est.inlier_fraction > 0.95 and est.label_agreement > 0.95 and est.rmse_m < 0.003


@pytest.mark.parametrize("name,yaw", [("hammer", -2.5), ("spoon", 0.7), ("ladle", 1.9), ("scissors", -0.4)])
def test_known_pose_from_a_partial_noisy_view(name, yaw):
    rng = np.random.default_rng(2)
    T = _pose(yaw)
    P, L = _view(name, T, rng, noise_m=0.002)
    assert len(P) < 0.8 * len(MODELS[name].points_m)  # the camera sees only part of the object
    # 10 % of the points are outliers: scattered around the object with random labels.
    n_out = len(P) // 10
    P = np.vstack([P, P.mean(axis=0) + rng.uniform(-0.15, 0.15, size=(n_out, 3))])
    L = np.concatenate([L, rng.choice(sorted(MODELS[name].label_set), n_out)])
    est = affordance_icp(P, L, MODELS[name], config=UP)
    t_err, r_err = _errors(est, T)
    assert t_err < 0.01 and r_err < 5.0, (t_err, r_err)


def test_labels_missing_from_the_source_are_ignored():
    rng = np.random.default_rng(3)
    T = _pose(0.9)
    P, L = _view("knife", T, rng, noise_m=0.001)
    junk = P.mean(axis=0) + rng.uniform(-0.1, 0.1, size=(200, 3))  # a "pound" blob the knife has no part for
    est = affordance_icp(np.vstack([P, junk]), np.concatenate([L, np.full(200, 5)]), MODELS["knife"], config=UP)
    assert est.n_points <= len(P)
    t_err, r_err = _errors(est, T)
    assert t_err < 0.01 and r_err < 5.0


def test_a_symmetric_wrong_minimum_is_escaped_by_restarts():
    """Upside down about its long axis the hammer still puts handle on handle and head on head:
    ICP from there stays in that minimum; the restarts (yaws, flips) find the true pose."""
    rng = np.random.default_rng(4)
    T = _pose(0.6)
    P, L = _view("hammer", T, rng, noise_m=0.001)
    flipped = T.compose(Pose(position_m=(0.0, 0.0, 0.0), quat_wxyz=tuple(axis_angle_to_quat([1, 0, 0], math.pi))))
    stuck = affordance_icp(P, L, MODELS["hammer"], initial=flipped, config=AffordanceICPConfig(restarts=False))
    assert stuck.restarts == 1 and _errors(stuck, T)[1] > 90.0
    est = affordance_icp(P, L, MODELS["hammer"], initial=flipped, config=UP)
    assert est.restarts > 10 and est.cost < stuck.cost
    t_err, r_err = _errors(est, T)
    assert t_err < 0.01 and r_err < 5.0


def test_too_few_labelled_points_name_the_count():
    P = np.random.default_rng(5).normal(size=(12, 3))
    with pytest.raises(PerceptionError, match="got 12 of 12"):
        affordance_icp(P, np.ones(12, dtype=np.uint8), MODELS["hammer"])
    with pytest.raises(PerceptionError, match="got 0 of 40"):  # labels the source has no part of
        affordance_icp(np.zeros((40, 3)), np.full(40, 3, dtype=np.uint8), MODELS["hammer"])
    with pytest.raises(ConfigError, match="N x 3"):
        affordance_icp(np.zeros((40, 2)), np.ones(40), MODELS["hammer"])


def test_present_labels_counts_and_ignores_background():
    labels = np.array([0] * 100 + [1] * 40 + [2] * 5 + [5] * 31)
    assert present_labels(labels, 30) == {1, 5}


@pytest.mark.parametrize("seen,rule,observation", [
    ({1, 2}, "generic-tool", "knife"), ({1, 5}, "generic-tool", "hammer"), ({1, 3}, "generic-tool", "spoon"),
    ({1, 3, 4}, "generic-tool", "spoon"), ({1, 6}, "generic-tool", "spatula"), ({1, 4}, "generic-tool", "mug"),
    ({4, 7}, "paper-cup", "paper-cup"), ({1, 7}, "paper-cup", "bottle"), ({7}, "paper-cup", "paper-cup"),
])
def test_select_source_maps_the_affordances_seen(seen, rule, observation):
    assert select_source(seen, "observation", MODELS).name == observation
    src = select_source(seen, "rule", MODELS)
    assert src.name == rule
    if rule == "generic-tool":  # the utility part takes the utility seen
        utility = (seen - {1}) and min(seen - {1}, key=[2, 3, 5, 6, 4].index)
        assert src.label_set == {1, utility or GENERIC_UTILITY_LABEL}


def test_select_source_errors():
    with pytest.raises(PerceptionError, match="no affordance"):
        select_source({0}, "rule", MODELS)
    with pytest.raises(ConfigError, match="accepted: rule, observation"):
        select_source({1}, "learned", MODELS)  # type: ignore[arg-type]


def test_a_generic_source_finds_the_handle_end():
    """The rule method's generic tool on a spatula: the shape differs, the handle end does not."""
    rng = np.random.default_rng(6)
    T = _pose(-1.2)
    P, L = _view("spatula", T, rng, noise_m=0.002)
    est = affordance_icp(P, L, select_source(present_labels(L), "rule", MODELS), config=UP)
    minus_x = -est.T_frame_object.rotation[:, 0]
    assert minus_x @ -T.rotation[:, 0] > math.cos(math.radians(30))
