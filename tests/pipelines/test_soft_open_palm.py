"""The soft open-palm pipelines: the grasp pose from a box and a hand frame, the registry, and one
episode of each pipeline end to end on rendered frames."""
import numpy as np
import pytest

from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.bench.policies import POLICIES
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, quat_to_matrix
from handoverkit.core.observations import HandObservation, OrientedBox, PointCloud
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.pipelines import PIPELINES
from handoverkit.pipelines.soft_grasp import box_to_world, grasp_rotation, plan_soft_grasp, tilt_about_tool_y
from handoverkit.sim.effectors.soft import closing_reach_m
from handoverkit.sim.scenes import compose


def _tilted_box(tilt_deg: float = 20.0, yaw_deg: float = 30.0) -> OrientedBox:
    """A 6 x 3 x 4 cm box lying on a hand plane tilted `tilt_deg` about world x, yawed in the plane."""
    R_plane = quat_to_matrix(axis_angle_to_quat(np.array([1.0, 0, 0]), np.radians(tilt_deg)))
    R_yaw = quat_to_matrix(axis_angle_to_quat(np.array([0, 0, 1.0]), np.radians(yaw_deg)))
    return OrientedBox(center_m=np.array([0.55, 0.0, 0.95]), R_frame_box=R_plane @ R_yaw,
                       extent_m=np.array([0.06, 0.03, 0.04]), frame="world")


def test_the_grasp_z_is_against_the_hand_normal_and_y_along_the_shortest_in_plane_side():
    box = _tilted_box()
    R = grasp_rotation(box)
    normal, minor = box.R_frame_box[:, 2], box.R_frame_box[:, 1]
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(R[:, 2], -normal)  # the approach goes into the palm
    assert abs(R[:, 1] @ minor) == pytest.approx(1.0)  # y along the 3 cm side
    assert R[:, 0] @ [1.0, 0, 0] > 0  # of the two signs, the fingers toward the preferred direction
    assert grasp_rotation(box, preferred_x=np.array([-1.0, 0, 0]))[:, 0] @ [1.0, 0, 0] < 0


def test_the_plan_sits_at_the_offset_above_the_centre_and_descends_past_the_hand_plane():
    box = _tilted_box()
    plan = plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02)
    n = box.R_frame_box[:, 2]
    assert np.allclose(plan.hand_normal, n)
    assert np.allclose(plan.above.position_m, box.center_m + 0.08 * n)
    assert plan.descent_m == pytest.approx(0.08 + 0.02 + 0.02)  # offset + half the 4 cm height + margin
    deepest = np.asarray(plan.deepest.position_m)
    assert np.allclose(deepest, box.center_m - 0.04 * n)  # 2 cm under the plane (the box's bottom face)
    assert np.allclose(plan.above.rotation, plan.deepest.rotation)
    with pytest.raises(ConfigError):
        plan_soft_grasp(OrientedBox(center_m=box.center_m, R_frame_box=box.R_frame_box, extent_m=box.extent_m,
                                    frame="camera"), offset_m=0.08, below_plane_m=0.0)


def test_a_tilted_approach_dips_the_fingers_toward_the_palm_and_still_descends_along_the_normal():
    box = _tilted_box()
    flat = plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02)
    tilted = plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02, tilt_rad=np.radians(20))
    n = box.R_frame_box[:, 2]
    assert np.allclose(tilted.above.position_m, flat.above.position_m)  # same positions along the normal
    assert np.allclose(tilted.deepest.position_m, flat.deepest.position_m)
    R0, R = flat.above.rotation, tilted.above.rotation
    assert np.allclose(R[:, 1], R0[:, 1])  # turned about the tool y axis
    assert R[:, 0] @ -n == pytest.approx(np.sin(np.radians(20)))  # the fingers point 20 deg into the palm
    assert np.allclose(R @ tilt_about_tool_y(np.radians(20)).T[:, 2], -n)  # the descent direction, tool frame
    assert np.allclose(tilt_about_tool_y(0.0), np.eye(3))
    with pytest.raises(ConfigError, match="60 deg"):
        plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02, tilt_rad=np.radians(70))
    with pytest.raises(ConfigError, match="approach_tilt_deg"):
        PIPELINES.get("soft-open-palm").config(approach_tilt_deg=90.0)


def test_a_camera_frame_box_goes_to_the_world():
    box = _tilted_box()
    T = Pose(position_m=(0.3, -0.3, 1.5), quat_wxyz=tuple(axis_angle_to_quat(np.array([1.0, 0, 0]), 2.2)))
    cam = OrientedBox(center_m=T.rotation.T @ (box.center_m - np.asarray(T.position_m)),
                      R_frame_box=T.rotation.T @ box.R_frame_box, extent_m=box.extent_m, frame="camera")
    back = box_to_world(cam, T)
    assert back.frame == "world" and np.allclose(back.center_m, box.center_m)
    assert np.allclose(back.R_frame_box, box.R_frame_box)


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
    from handoverkit.pipelines.soft_open_palm import SOFT_SPINE, SoftHandoverConfig, SoftOpenPalm

    spec = EpisodeSpec(scene_name="open-palm-golf-ball", scene=compose("open-palm-golf-ball"), seed=0)
    cfg = replace(SoftHandoverConfig(), camera="wrist", spine=replace(SOFT_SPINE, perception_timeout_s=0.3))  # sees no hand from home
    out = run_episode(spec, lambda: HandoverSpine(SoftOpenPalm(cfg)))
    assert out.status is EpisodeStatus.PERCEPTION_FAILURE and "nothing to plan from within 0.3 s" in out.reason


def test_round_boxes_lay_the_fingers_along_the_given_direction():
    from handoverkit.pipelines.soft_grasp import rotation_with_fingers_along

    box = _tilted_box()
    R = rotation_with_fingers_along(box, np.array([1.0, 0.2, 0.0]))
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(R[:, 2], -box.R_frame_box[:, 2])
    assert R[:, 0] @ [1.0, 0.2, 0.0] > 0.9
    plan = plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02, rotation=R)
    assert np.allclose(plan.above.rotation, R, atol=1e-9)


@pytest.mark.parametrize("height_m", [0.02, 0.064, 0.12])
@pytest.mark.sim
def test_the_approach_pose_clears_a_tall_box_with_the_whole_hand(height_m):
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.pipelines.soft_open_palm import SoftHandoverConfig, SoftOpenPalm
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.world import SimWorld

    robot = SimRobot(SimWorld(build_scene(compose("open-palm-golf-ball")), seed=0))
    strategy, cfg = SoftOpenPalm(), SoftHandoverConfig()
    flat = _tilted_box(tilt_deg=0.0)
    strategy.box = OrientedBox(center_m=np.array([0.55, 0.0, 0.90 + height_m / 2]), R_frame_box=flat.R_frame_box,
                               extent_m=np.array([0.06, 0.03, height_m]), frame="world")
    strategy.hand_x_world = np.array([1.0, 0.0, 0.0])
    plan = strategy._plan_grasp(robot)
    top_z = 0.90 + height_m
    lowest_z = plan.above.position_m[2] - robot.effector.closing_reach_m  # palm down: the tool z is world -z
    assert lowest_z >= top_z + cfg.approach_clearance_m - 1e-9
    assert plan.above.position_m[2] >= strategy.box.center_m[2] + cfg.offset_m - 1e-9  # never below the seed's offset
    assert plan.deepest.position_m[2] == pytest.approx(0.90 - cfg.below_plane_m)  # the descent still ends past the plane


@pytest.mark.sim
def test_the_baseline_puts_a_pinching_hands_pinch_point_over_the_box_clear_of_the_palm():
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.pipelines.soft_open_palm import SoftBaselinePinch, SoftHandoverConfig
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.world import SimWorld

    robot = SimRobot(SimWorld(build_scene(compose("open-palm-golf-ball", effector="soft-hand-19")), seed=0))
    strategy, cfg = SoftBaselinePinch(), SoftHandoverConfig()
    flat = _tilted_box(tilt_deg=0.0)
    palm_z, height = 0.90, 0.03
    strategy.box = OrientedBox(center_m=np.array([0.55, 0.0, palm_z + height / 2]), R_frame_box=flat.R_frame_box,
                               extent_m=np.array([0.06, 0.03, height]), frame="world")
    strategy.hand_x_world = np.array([1.0, 0.0, 0.0])
    # the hand keypoints saw the palm 1 cm lower than the box's bottom face
    strategy.hand_points_world = [np.array([0.5, 0.0, palm_z - 0.01])] * 3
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


def _sparse_frame(hand_at_m, n_points: int, rng):
    """A frame-like object and a chain result: a hand at `hand_at_m` (camera at the world origin) with
    `n_points` object points in a 6 x 2 cm patch 5 mm above its plane."""
    from types import SimpleNamespace

    from handoverkit.perception.chain import ChainResult

    hand_at = np.asarray(hand_at_m, float)
    hand = HandObservation(keypoints_px=np.zeros((21, 2)), keypoints_camera_m=np.zeros((21, 3)),
                           keypoint_valid=np.ones(21, bool), plane_inlier=np.ones(21, bool), handedness="Right",
                           score=0.9, position_camera_m=hand_at, T_camera_hand=Pose(position_m=tuple(hand_at)),
                           plane_residual_m=0.002)
    pts = hand_at + np.column_stack([rng.uniform(-0.03, 0.03, n_points), rng.uniform(-0.01, 0.01, n_points),
                                     np.full(n_points, 0.005)])
    res = ChainResult(hand=hand, object_points=PointCloud(points_m=pts, frame="camera"))
    return SimpleNamespace(T_world_camera=Pose(position_m=(0.0, 0.0, 0.0))), res


def test_sparse_frames_of_a_still_hand_are_pooled_into_one_box():
    from handoverkit.pipelines.soft_open_palm import SoftOpenPalm

    strategy, rng = SoftOpenPalm(), np.random.default_rng(0)
    strategy.sparse_frames = []
    assert strategy._accumulated_box(*_sparse_frame((0, 0, 1.0), 4, rng)) is None  # 4 points: too few for a box
    assert strategy._accumulated_box(*_sparse_frame((0, 0, 1.002), 4, rng)) is None  # 8
    box = strategy._accumulated_box(*_sparse_frame((0, 0.003, 1.0), 4, rng))  # 12 points of a hand within 1 cm
    assert box is not None and box.frame == "world"
    assert np.allclose(box.center_m[:2], [0.0, 0.0], atol=0.02) and 0.03 < box.extent_m[0] <= 0.06
    assert strategy._accumulated_box(*_sparse_frame((0, 0.05, 1.0), 4, rng)) is None  # the hand moved: start again
    assert len(strategy.sparse_frames) == 1
    assert strategy._accumulated_box(*_sparse_frame((0, 0.05, 1.0), 60, rng)) is None  # a dense frame: its own box
    assert strategy.sparse_frames == []
    with pytest.raises(ConfigError, match="accumulate"):
        PIPELINES.get("soft-open-palm").config(accumulate_frames=0)


def test_the_views_script_refuses_an_unknown_object_or_setting_in_one_line(capsys, tmp_path):
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "scripts" / "soft_episode_views.py"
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
    from handoverkit.pipelines.soft_open_palm import SoftHandoverConfig, SoftOpenPalm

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
