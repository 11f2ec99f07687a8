"""The soft open-palm pipelines: the grasp pose from a box and a hand frame, the registry, and one
episode of each pipeline end to end on rendered frames."""
from types import SimpleNamespace

import numpy as np
import pytest

from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.bench.policies import POLICIES
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose
from handoverkit.core.observations import OrientedBox
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.pipelines import PIPELINES
from handoverkit.pipelines.soft_open_palm import SoftHandoverConfig
from handoverkit.sim.effectors.soft import closing_reach_m
from handoverkit.sim.scenes import compose


@pytest.mark.sim
def test_the_soft_hand_reaches_furthest_open_and_least_closed():
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.world import SimWorld

    world = SimWorld(build_scene(compose("open-palm-golf-ball")), seed=0)
    try:
        open_, closed = (closing_reach_m(world.model, world.tcp_site, [c]) for c in (0.0, 1.0))
        sweep = closing_reach_m(world.model, world.tcp_site, np.linspace(0, 1, 11))
    finally:
        world.close()
    assert 0.0 < closed < open_ <= sweep < 0.12


def test_both_pipelines_are_registered_as_policies():
    for name in ("soft-open-palm", "soft-baseline-pinch"):
        assert name in PIPELINES and name in POLICIES


def _episode(policy: str, obj: str, seed: int = 0):
    spec = EpisodeSpec(scene_name="open-palm-golf-ball", scene=compose("open-palm-golf-ball", object=obj), seed=seed)
    return run_episode(spec, POLICIES.get(policy))


@pytest.mark.episode
@pytest.mark.sim
def test_one_soft_open_palm_episode_succeeds_with_its_timings():
    out = _episode("soft-open-palm", "tennis-ball")
    assert out.timings.perception_s > 0 and out.timings.planning_s > 0
    phases = [e[1] for e in out.events]
    assert phases[:3] == ["perceive", "reach", "settle"]
    assert any(p.startswith("descent stopped") for p in phases)
    assert out.max_human_force_n < 140.0
    assert out.status is EpisodeStatus.SUCCESS, out.reason


@pytest.mark.episode
@pytest.mark.sim
def test_one_baseline_pinch_episode_takes_the_ball_without_touching_the_palm():
    out = _episode("soft-baseline-pinch", "tennis-ball")
    phases = [e[1] for e in out.events]
    assert phases[:8] == ["perceive", "reach", "settle", "approach", "close", "lift", "confirm_hold", "wait_release"]
    # as measured: the pinch holds the ball through the giver's release, and loses it on the way to the goal
    assert out.status is EpisodeStatus.OBJECT_DROP and "let_go" in phases, (out.status, out.reason)
    assert out.max_human_force_n < 1.0  # position control, stopped above the palm


@pytest.mark.episode
@pytest.mark.sim
def test_no_stable_box_is_a_perception_failure():
    from dataclasses import replace

    from handoverkit.control.handover import HandoverSpine
    from handoverkit.pipelines.soft_open_palm import SOFT_SPINE, SoftOpenPalm

    spec = EpisodeSpec(scene_name="open-palm-golf-ball", scene=compose("open-palm-golf-ball"), seed=0)
    cfg = replace(SoftHandoverConfig(), camera="wrist", spine=replace(SOFT_SPINE, perception_timeout_s=0.3))  # sees no hand from home
    out = run_episode(spec, lambda: HandoverSpine(SoftOpenPalm(cfg)))
    assert out.status is EpisodeStatus.PERCEPTION_FAILURE and "nothing to plan from within 0.3 s" in out.reason


@pytest.mark.parametrize("height_m", [0.02, 0.064, 0.12])
@pytest.mark.sim
def test_the_approach_pose_clears_a_tall_box_with_the_whole_hand(height_m, tilted_box):
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.pipelines.soft_open_palm import SoftOpenPalm
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.world import SimWorld

    robot = SimRobot(SimWorld(build_scene(compose("open-palm-golf-ball")), seed=0))
    strategy, cfg = SoftOpenPalm(), SoftHandoverConfig()
    flat = tilted_box(tilt_deg=0.0)
    strategy.box = OrientedBox(center_m=np.array([0.55, 0.0, 0.90 + height_m / 2]), R_frame_box=flat.R_frame_box,
                               extent_m=np.array([0.06, 0.03, height_m]), frame="world")
    strategy.seen = SimpleNamespace(hand_x_world=np.array([1.0, 0.0, 0.0]), hand_points_world=[])
    plan = strategy._plan_grasp(robot)
    top_z = 0.90 + height_m
    lowest_z = plan.above.position_m[2] - robot.effector.closing_reach_m  # palm down: the tool z is world -z
    assert lowest_z >= top_z + cfg.approach_clearance_m - 1e-9
    assert plan.above.position_m[2] >= strategy.box.center_m[2] + cfg.offset_m - 1e-9  # never below the seed's offset
    assert plan.deepest.position_m[2] == pytest.approx(0.90 - cfg.below_plane_m)  # the descent still ends past the plane


@pytest.mark.sim
def test_the_baseline_puts_a_pinching_hands_pinch_point_over_the_box_clear_of_the_palm(tilted_box):
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.pipelines.soft_open_palm import SoftBaselinePinch
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.world import SimWorld

    robot = SimRobot(SimWorld(build_scene(compose("open-palm-golf-ball", effector="soft-hand-19")), seed=0))
    strategy, cfg = SoftBaselinePinch(), SoftHandoverConfig()
    flat = tilted_box(tilt_deg=0.0)
    palm_z, height = 0.90, 0.03
    strategy.box = OrientedBox(center_m=np.array([0.55, 0.0, palm_z + height / 2]), R_frame_box=flat.R_frame_box,
                               extent_m=np.array([0.06, 0.03, height]), frame="world")
    # the hand keypoints saw the palm 1 cm lower than the box's bottom face
    strategy.seen = SimpleNamespace(hand_x_world=np.array([1.0, 0.0, 0.0]),
                                    hand_points_world=[np.array([0.5, 0.0, palm_z - 0.01])] * 3)
    plan = strategy._plan_grasp(robot)
    pose = strategy.descent_end(robot, plan)
    R = pose.rotation
    pinch_w = np.asarray(pose.position_m) + R @ np.asarray(robot.effector.pinch_point_tool_m)
    assert np.allclose(pinch_w[:2], strategy.box.center_m[:2], atol=1e-9)  # over the box centre
    seen_palm_z = palm_z - 0.01
    e = robot.effector
    # at the box centre's height, or higher where the closing pinch would come within the clearance of the palm
    expected = max(palm_z + height / 2, seen_palm_z + e.pinch_reach_m + cfg.palm_clearance_m - e.pinch_point_tool_m[2])
    assert pinch_w[2] == pytest.approx(expected)
    lowest_z = pose.position_m[2] - e.pinch_reach_m  # palm down: the tool z is world -z
    assert lowest_z >= seen_palm_z + cfg.palm_clearance_m - 1e-9


def test_the_views_script_refuses_an_unknown_object_or_setting_in_one_line(capsys, tmp_path):
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[3] / "scripts" / "soft_episode_views.py"
    spec = importlib.util.spec_from_file_location("soft_episode_views", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for argv, word in ((["--object", "no-such-object"], "no-such-object"), (["--set", "bogus=1"], "bogus")):
        assert module.main([*argv, "--out", str(tmp_path / "v.png")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and word in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "v.png").exists()


def test_pressing_while_closing_moves_the_target_on_along_the_descent_with_the_closure():
    from types import SimpleNamespace

    from handoverkit.control.impedance import GuardedMove
    from handoverkit.pipelines.soft_open_palm import SoftOpenPalm

    seen = []
    robot = SimpleNamespace(set_impedance=lambda target, gains, posture: seen.append(np.asarray(target.position_m)))
    for press in (0.0, 0.05):
        strategy = SoftOpenPalm(SoftHandoverConfig(press_while_closing_m=press))
        strategy.target = Pose(position_m=(0.5, 0.0, 1.0))
        strategy.guard = GuardedMove(start=strategy.target, direction=np.array([0.0, 0.0, -1.0]), distance_m=0.1,
                                     speed_mps=0.06, threshold_n=5.0, t0_s=0.0)
        strategy.gains, strategy.posture = None, None
        for progress in (0.0, 0.5, 1.0):
            strategy.hold_during_close(robot, progress)
    assert [p[2] for p in seen[:3]] == [1.0, 1.0, 1.0]  # the seed: the target stays where the descent stopped
    assert [p[2] for p in seen[3:]] == pytest.approx([1.0, 0.975, 0.95])  # on along the descent, with the closure
    with pytest.raises(ConfigError, match="press_while_closing_m"):
        SoftHandoverConfig(press_while_closing_m=0.5)


def test_the_approach_pre_shape_is_the_hands_own_unless_set():
    from dataclasses import replace

    from handoverkit.control.robots.fake import EFFECTORS as FAKE_HANDS
    from handoverkit.core.effector import EffectorKind, SetClosure
    from handoverkit.pipelines.soft_open_palm import SoftBaselinePinch, SoftOpenPalm
    from handoverkit.pipelines.soft_open_palm.config import DEFAULT_PRESHAPE

    plain = FAKE_HANDS[EffectorKind.SOFT]
    own = replace(plain, preshape_closure=0.22)

    def command(strategy, hand):
        return strategy.preshape_command(SimpleNamespace(effector=hand))

    assert command(SoftOpenPalm(), own) == SetClosure(closure=0.22)
    assert command(SoftOpenPalm(), plain) == SetClosure(closure=DEFAULT_PRESHAPE)  # a hand that gives none
    assert command(SoftOpenPalm(SoftHandoverConfig(preshape=0.5)), own) == SetClosure(closure=0.5)
    assert command(SoftBaselinePinch(), own) == SetClosure(closure=0.0)  # the baseline approaches open
    with pytest.raises(ConfigError, match="preshape"):
        SoftHandoverConfig(preshape=1.2)


@pytest.mark.sim
def test_each_soft_hand_gives_the_same_pre_shape_of_its_fingers():
    from handoverkit.sim.effectors import EFFECTORS, soft, soft_iit

    assert EFFECTORS.get("soft-hand").preshape_closure == soft.PRESHAPE == 0.35
    iit = EFFECTORS.get("soft-hand-iit")
    assert iit.preshape_closure == pytest.approx(0.35 / soft_iit.BALANCE)
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.sim.scene import SceneConfig, build_scene
    from handoverkit.sim.world import SimWorld

    world = SimWorld(build_scene(SceneConfig(effector="soft-hand-iit", object="tennis-ball", cameras=())), seed=0)
    assert SimRobot(world).effector.preshape_closure == iit.preshape_closure  # through the robot boundary
