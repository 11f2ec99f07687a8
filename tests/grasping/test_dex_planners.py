"""The five-finger grasp planners' registry and their candidates on synthetic partial clouds."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, ObservationError
from handoverkit.grasping.dex_hand_model import hand_shape, signed_distance
from handoverkit.grasping.dex_planner_base import PlannerContext, TaxonomyJoints
from handoverkit.grasping.dex_planners import DEX_PLANNERS
from handoverkit.learning.dex_data.taxonomy import TAXONOMIES, TAXONOMY_NAMES
from handoverkit.pipelines.dexterous.config import DexterousAhgConfig

TOWARD = np.array([-1.0, 0.0, 0.0])  # the giver across the table: the robot at -x
CENTER = np.array([0.55, 0.0, 1.0])


def _context(names=TAXONOMY_NAMES):
    return PlannerContext(taxonomies=tuple(TaxonomyJoints(name=t.name, initial_rad=t.initial, final_rad=t.final)
                                           for t in TAXONOMIES if t.name in names))


def _ball(radius_m=0.033, n=400, seed=0):
    """The half of a ball the robot's camera sees (the points facing -x), under the planner's 256."""
    d = np.random.default_rng(seed).normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return CENTER + radius_m * d[d[:, 0] < 0.2]


def _cylinder(radius_m=0.02, height_m=0.16, n=250, seed=0):
    rng = np.random.default_rng(seed)
    th, z = rng.uniform(-np.pi / 2, np.pi / 2, n) + np.pi, rng.uniform(-height_m / 2, height_m / 2, n)
    return CENTER + np.stack([radius_m * np.cos(th), radius_m * np.sin(th), z], axis=1)


def test_both_planners_are_registered_and_selectable_by_config():
    assert {"ahg", "analytic"} <= set(DEX_PLANNERS.names())
    assert DexterousAhgConfig().planner == "ahg"  # the default is unchanged
    assert DexterousAhgConfig(planner="analytic").planner == "analytic"
    with pytest.raises(ConfigError, match="accepted: ahg"):
        DexterousAhgConfig(planner="dvgg-missing")
    with pytest.raises(ConfigError, match="taxonomies"):
        DexterousAhgConfig(taxonomies=("power-grip",))
    with pytest.raises(ConfigError, match="object_cloud"):
        DexterousAhgConfig(object_cloud="middle")


@pytest.mark.parametrize("cloud", [_ball(), _cylinder()], ids=["ball", "cylinder"])
def test_analytic_candidates_are_well_formed_and_face_away_from_the_robot(cloud):
    grasps = DEX_PLANNERS.get("analytic")(_context()).propose(cloud, viewpoint_m=np.array([0.0, 0.0, 1.2]),
                                                             toward_robot=TOWARD)
    assert len(grasps) > 20
    scores = [g.score for g in grasps]
    assert scores == sorted(scores, reverse=True) and 0.0 < scores[-1] and scores[0] <= 1.0
    for g in grasps[:50]:
        assert g.taxonomy in TAXONOMY_NAMES and g.joints_rad.shape == (20,)
        assert np.allclose(g.rotation.T @ g.rotation, np.eye(3), atol=1e-9) and np.linalg.det(g.rotation) > 0.999
        assert float(g.approach @ TOWARD) <= 1e-9  # from the robot's side
        assert np.min(np.linalg.norm(cloud - g.position_m, axis=1)) < 0.035  # at the surface it faces
        # the pre-shape does not enter the cloud; the grasp joints close onto it
        local = (cloud - g.position_m) @ g.rotation
        initial = next(t.initial for t in TAXONOMIES if t.name == g.taxonomy)
        assert signed_distance(hand_shape(initial), local).min() >= -0.0031
        assert signed_distance(hand_shape(g.joints_rad), local).min() < 0.01
    # the best grasps come from the robot: the approach within 60 deg of straight away from it
    assert float(grasps[0].approach @ -TOWARD) > 0.5


def test_the_analytic_planner_proposes_only_the_taxonomies_it_is_given():
    three = ("parallel-extension", "pen-pinch", "precision-sphere")
    grasps = DEX_PLANNERS.get("analytic")(_context(three)).propose(_ball(), viewpoint_m=np.zeros(3), toward_robot=TOWARD)
    assert grasps and {g.taxonomy for g in grasps} <= set(three)


def test_the_analytic_planner_refuses_too_few_points():
    with pytest.raises(ObservationError, match="at least 16"):
        DEX_PLANNERS.get("analytic")(_context()).propose(CENTER[None] + np.zeros((5, 3)), viewpoint_m=np.zeros(3),
                                                         toward_robot=TOWARD)


def test_the_ahg_planner_gives_every_taxonomy_with_the_tables_names():
    planner = DEX_PLANNERS.get("ahg")(PlannerContext(weights="ahg-small"))
    planner.prepare()
    grasps = planner.propose(_ball(), viewpoint_m=np.array([0.0, 0.0, 1.2]), toward_robot=TOWARD)
    assert {g.taxonomy for g in grasps} == set(TAXONOMY_NAMES)
    assert all(g.rotation.shape == (3, 3) and g.joints_rad.shape == (20,) for g in grasps[:20])
    assert [g.score for g in grasps[:20]] == sorted((g.score for g in grasps[:20]), reverse=True)


def test_the_cvae_planner_samples_well_formed_grasps_near_the_cloud():
    from handoverkit.grasping.dex_cvae import DEFAULT_WEIGHTS, SAMPLES_PER_TAXONOMY

    # shipped with the package (python -m handoverkit.grasping.dex_cvae runs/dex_sim_ahg/train remakes it)
    assert DEFAULT_WEIGHTS.is_file(), f"{DEFAULT_WEIGHTS} is missing"
    planner = DEX_PLANNERS.get("cvae")(_context(("pen-pinch", "large-wrap")))
    cloud = _ball()
    grasps = planner.propose(cloud, viewpoint_m=np.array([0.0, 0.0, 1.2]), toward_robot=TOWARD)
    assert len(grasps) == 2 * SAMPLES_PER_TAXONOMY and {g.taxonomy for g in grasps} == {"pen-pinch", "large-wrap"}
    for g in grasps:
        assert np.allclose(g.rotation.T @ g.rotation, np.eye(3), atol=1e-6) and np.linalg.det(g.rotation) > 0.999
        assert g.joints_rad.shape == (20,) and np.isfinite(g.joints_rad).all()
        assert np.linalg.norm(g.position_m - cloud.mean(axis=0)) < 0.15  # a hand at the object, not anywhere
    assert [g.score for g in grasps] == sorted((g.score for g in grasps), reverse=True)


def test_the_cvae_planner_without_weights_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        DEX_PLANNERS.get("cvae")(PlannerContext(planner_weights=str(tmp_path / "none.pt")))
