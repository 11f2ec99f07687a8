"""The robot-to-human pipelines (the affordance seed): orientation candidates, configuration, and
one episode each on the rendered scene through the robot interface."""
import numpy as np
import pytest

from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.grasping.orientation import ObservationOrientation, orientation_satisfies_rule
from handoverkit.pipelines import PIPELINES
from handoverkit.pipelines.robot_to_human import RobotToHuman, RobotToHumanConfig, RobotToHumanRandom
from handoverkit.sim.scenes import SCENES

HAMMER = frozenset({1, 5})  # grasp + pound
MUG = frozenset({1, 4})  # grasp + contain
BOWL = frozenset({4, 7})  # contain + wrap-grasp


@pytest.mark.parametrize("labels,category", [(HAMMER, "hammer"), (MUG, "mug"), (BOWL, "bowl")])
def test_every_rule_candidate_satisfies_the_rule(labels, category):
    candidates = list(RobotToHuman()._orientations(labels))
    assert len(candidates) >= 5  # the freedom the rule leaves, for the arm's reach
    for R in candidates:
        assert orientation_satisfies_rule(category, R), np.round(R, 2)


def test_observation_and_random_methods():
    obs = ObservationOrientation.from_file()
    q = obs.orientation(HAMMER)
    assert np.isclose(np.linalg.norm(q), 1.0)
    strategy = RobotToHumanRandom(RobotToHumanConfig(random_draws=7))
    strategy.rng = np.random.default_rng(0)
    draws = list(strategy._orientations(HAMMER))
    assert len(draws) == 7
    assert all(np.allclose(R.T @ R, np.eye(3), atol=1e-9) for R in draws)
    assert len({tuple(np.round(R.ravel(), 3)) for R in draws}) == 7


def test_bad_configuration_is_a_clear_error():
    with pytest.raises(ConfigError, match="handover_height_m"):
        RobotToHumanConfig(handover_height_m=3.0)
    with pytest.raises(ConfigError, match="min_object_pixels"):
        RobotToHumanConfig(min_object_pixels=1)
    with pytest.raises(ConfigError, match="crop_margin"):
        RobotToHumanConfig(crop_margin=5.0)
    with pytest.raises(ConfigError, match="accepted: '' \\(the default\\), 'unet'"):
        RobotToHumanConfig(segmenter="no/such/weights.pt")
    assert RobotToHumanConfig(segmenter="unet").segmenter == "unet"


# What each method does on this scene and seed, as measured: every method is still presenting the
# hammer when the 12 s end (the observed orientation had no reachable pose while the presentation
# used a second look, which the hand around the object spoiled).
ENDS = {"r2h-rule": EpisodeStatus.TIMEOUT, "r2h-observation": EpisodeStatus.TIMEOUT,
        "r2h-random": EpisodeStatus.TIMEOUT}
PICK_UP = ["perceive", "reach", "settle", "descend", "close", "lift", "confirm_hold"]


@pytest.mark.parametrize("name", ["r2h-rule", "r2h-observation", "r2h-random"])
@pytest.mark.episode
@pytest.mark.sim
def test_one_episode_on_the_rendered_scene(name):
    """From the table camera's frame: segment, match, plan, pick the hammer up and hold it; then
    present it."""
    scene = SCENES.get("robot-to-human-hammer")
    policies = []

    def build():
        policies.append(PIPELINES.get(name).build())
        return policies[-1]

    out = run_episode(EpisodeSpec(scene_name="robot-to-human-hammer", scene=scene, seed=0, max_sim_s=12), build)
    assert out.status is ENDS[name], out.reason
    trace = policies[0].strategy.trace
    labels = set(trace[0]["labels"])
    assert {1, 5} <= labels <= set(range(1, 8)) and trace[0]["source"]  # perception found the handle and the head
    phases = [e for _, e in out.events]
    assert phases[:len(PICK_UP)] == PICK_UP, phases
    assert ("present" in phases) == (out.status is EpisodeStatus.TIMEOUT)
    assert out.max_human_force_n <= scene.contact_force_limit_n


def test_set_orientations_is_checked_before_any_episode_and_used(tmp_path, capsys, monkeypatch):
    import json

    from handoverkit.cli.main import main

    entry = PIPELINES.get("r2h-observation")
    good = tmp_path / "mine.json"
    q = [0.5, 0.5, -0.5, 0.5]
    good.write_text(json.dumps({"format": "handoverkit-orientations/1",
                                "classes": {"hammer": {"quat_wxyz": q, "affordances": [1, 5]}}}))
    policy = entry.build(overrides=(f"orientations={good}",))
    strategy = policy.strategy
    policy.close()
    monkeypatch.setattr(RobotToHuman, "start", lambda self, robot, task: None)  # no robot needed to load the file
    strategy.start(None, None)
    assert strategy.observed.classes == ("hammer",) and np.allclose(strategy.observed.quats_wxyz[0], q)
    for text, why in [("", "cannot read the orientation file"), ("{", "not JSON"), ('{"format": "x"}', "not a 'handoverkit")]:
        bad = tmp_path / "bad.json"
        bad.unlink(missing_ok=True)
        if text:
            bad.write_text(text)
        with pytest.raises(ConfigError, match=f"bad.json: {why}"):
            entry.build(overrides=(f"orientations={bad}",))
        # From the command line: one line naming the file, exit 2, no episode run (no results file).
        out = tmp_path / "runs"
        assert main(["episode", "robot-to-human-hammer", "--policy", "r2h-observation", "--episodes", "1",
                     "--set", f"orientations={bad}", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "bad.json" in err and why in err and "Traceback" not in err, err
        assert not (out / "episodes.jsonl").exists()
    with pytest.raises(ConfigError, match="unknown field 'orientations' of RobotToHumanConfig"):
        PIPELINES.get("r2h-rule").build(overrides=(f"orientations={good}",))


def test_the_presentation_keeps_the_pose_carried_from_the_closure():
    """No second look once the object is lifted: the camera then sees the hand around it, which the
    segmenter labels as object parts (measured: 60-177 deg off). The pose and the affordances of the
    look before the grasp stay; the oracle's `look_in_hand` gives its true in-hand pose instead."""
    from handoverkit.core.geometry import Pose
    from handoverkit.pipelines.robot_to_human import ObjectEstimate

    class NoLook:
        def tool_pose(self):
            return Pose(position_m=(0.4, 0.1, 1.0), quat_wxyz=(0.0, 1.0, 0.0, 0.0))

        def camera(self, name):
            raise AssertionError("the camera was read again after the lift")

    strategy = RobotToHuman()
    strategy.trace = []
    T = np.eye(4)
    T[:3, 3] = (0.0, 0.0, 0.03)
    strategy.T_tool_object = T.copy()
    strategy.estimate = estimate = ObjectEstimate(points_m=np.zeros((3, 3)), labels=np.ones(3, np.uint8),
                                                  labels_present=frozenset({1, 2}), T_world_object=Pose.from_matrix(T),
                                                  source="generic-tool")
    strategy._relocate(NoLook())
    assert np.array_equal(strategy.T_tool_object, T) and strategy.estimate is estimate
    turned = Pose(position_m=(0.4, 0.1, 0.97), quat_wxyz=(1.0, 0.0, 0.0, 0.0))
    strategy.look_in_hand = lambda robot, predicted: turned  # what the oracle does
    strategy._relocate(NoLook())
    assert np.allclose(NoLook().tool_pose().matrix @ strategy.T_tool_object, turned.matrix)
