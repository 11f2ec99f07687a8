"""The oracle baseline: it succeeds on an easy scene, fails with the right status, and is deterministic."""
import pytest

from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.bench.oracle import OracleParallelJaw
from handoverkit.bench.oracle_grasp import FINGER_TOUCH_M, grasp_candidates
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.sim.config import GiverConfig, HoldType, SceneConfig
from handoverkit.sim.objects import OBJECTS, ObjectModel, ObjectPart
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld

pytestmark = pytest.mark.sim

WIDE = "test-wide-ball"  # 9 cm across every way: wider than the 8 cm stroke


def _spec(obj: str, hold: HoldType, seed: int) -> EpisodeSpec:
    return EpisodeSpec(scene_name=f"{hold.value}-{obj}", scene=SceneConfig(object=obj, giver=GiverConfig(hold=hold)),
                       seed=seed)


@pytest.fixture(scope="module")
def banana_runs():
    spec = _spec("banana", HoldType.PINCH, 3)
    return run_episode(spec, OracleParallelJaw), run_episode(spec, OracleParallelJaw)


@pytest.mark.episode
def test_oracle_succeeds_on_a_pinched_banana(banana_runs):
    outcome = banana_runs[0]
    assert outcome.status is EpisodeStatus.SUCCESS, outcome.reason
    assert outcome.release_time_s is not None  # the giver let go before the robot carried it off
    assert outcome.max_human_force_n < 140.0


@pytest.mark.episode
def test_oracle_outcome_is_deterministic_for_a_seed(banana_runs):
    a, b = banana_runs
    assert (a.status, a.reason, a.events, a.metrics) == (b.status, b.reason, b.events, b.metrics)


@pytest.mark.episode
def test_object_wider_than_the_jaws_is_a_planning_failure(monkeypatch):
    ball = ObjectModel(name=WIDE, category="ball", source="test", mass_kg=0.05, rgba=(0.8, 0.2, 0.2, 1),
                       parts=(ObjectPart(name="ball", geom_type="sphere", size_m=(0.045,)),))
    monkeypatch.setitem(OBJECTS._entries, WIDE, ball)  # only for this test: the registry's contents are checked elsewhere
    outcome = run_episode(_spec(WIDE, HoldType.MULTI_FINGER, 0), OracleParallelJaw)
    assert outcome.status is EpisodeStatus.PLANNING_FAILURE
    assert "jaws" in outcome.reason


def test_grasp_candidates_keep_clear_of_the_giver_and_fit_the_jaws():
    world = SimWorld(build_scene(SceneConfig(object="soft-dice", giver=GiverConfig(hold=HoldType.MULTI_FINGER))), seed=0)
    cands = grasp_candidates(world)
    assert cands, "a 5.5 cm cube held by its far end has a free side to take"
    best = cands[0]
    assert 0.055 - 1e-3 <= best.width_m <= 0.08  # across the cube, at least its 5.5 cm side
    assert best.preshape_m <= world.scene.effector.max_aperture_m
    assert best.clearance_m >= FINGER_TOUCH_M  # at most a fingertip brushed, never pressed into
    assert [c.score for c in cands] == sorted((c.score for c in cands), reverse=True)


def test_a_reach_through_the_held_object_is_not_clear_and_one_around_it_is():
    from handoverkit.bench.oracle_grasp import reach_is_clear
    from handoverkit.core.geometry import Pose
    from handoverkit.sim.scenes import SCENES

    world = SimWorld(build_scene(SCENES.get("pinch-banana")))
    home = world.tcp_pose()
    obj = world.ground_truth().object_pose.position_m
    before = Pose(position_m=(obj[0] - 0.2, obj[1], obj[2]), quat_wxyz=home.quat_wxyz)
    beyond = Pose(position_m=(obj[0] + 0.15, obj[1], obj[2]), quat_wxyz=home.quat_wxyz)  # the line crosses the banana
    above = Pose(position_m=(home.position_m[0], home.position_m[1], home.position_m[2] + 0.1), quat_wxyz=home.quat_wxyz)
    assert not reach_is_clear(world, before, beyond, 0.08)
    assert reach_is_clear(world, home, above, 0.08)
