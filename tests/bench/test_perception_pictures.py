"""The report's pictures of what each pipeline family saw, on synthetic snapshots (no simulator),
and the timeline's panels: each limit on its own signal, every label whole inside the figure."""
import math

import numpy as np
import pytest

from handoverkit.bench.perception_pictures import perception_picture, plan_marks
from handoverkit.bench.picture_marks import YELLOW
from handoverkit.bench.timeline import merged_events, timeline_figure
from handoverkit.control.handover import GraspPlan, PerceptionSnapshot
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.effector import SetClosure
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings
from handoverkit.core.scan import LaserScan
from handoverkit.grasping.dex_filter import DexGrasp
from handoverkit.perception.handover_points import Box2D
from handoverkit.pipelines.dexterous.grasp import ChosenGrasp
from handoverkit.pipelines.dexterous.perception import DexObservation
from handoverkit.pipelines.fed_hanet.grasp import GraspChoice
from handoverkit.pipelines.fed_hanet.views import ViewCandidate
from handoverkit.pipelines.robot_to_human.perception import ObjectEstimate, R2HSeen

W, H = 160, 120
K = CameraIntrinsics(width_px=W, height_px=H, fx_px=100.0, fy_px=100.0, cx_px=80.0, cy_px=60.0)
CAMERA = Pose(position_m=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0))  # the optical frame is the world
PLAN = GraspPlan(pregrasp=Pose(position_m=(0.05, 0.0, 0.45), quat_wxyz=(1.0, 0.0, 0.0, 0.0)),
                 preshape=SetClosure(closure=0.0), object_center_m=(0.0, 0.0, 0.5))


def frame(name="table"):
    rgb = np.full((H, W, 3), 90, np.uint8)
    return RGBDFrame(rgb=rgb, depth_m=np.full((H, W), 0.5, np.float32), intrinsics=K, T_world_camera=CAMERA,
                     camera_name=name)


def blob(n=200, centre=(0.0, 0.0, 0.5), spread=0.03, seed=0):
    return np.asarray(centre) + np.random.default_rng(seed).uniform(-spread, spread, (n, 3))


def test_the_plan_is_projected_through_the_frames_camera():
    img = plan_marks(frame(), PLAN)
    # the object centre (0, 0, 0.5) is on the optical axis: the principal point, below the 22 px title
    assert tuple(img[22 + 60, 80]) == YELLOW
    assert plan_marks(frame(), None).shape == img.shape  # no plan: the frame alone


def test_robot_to_human_shows_affordances_model_and_receiver():
    pts = blob()
    labels = np.where(pts[:, 0] < 0, 1, 2).astype(np.uint8)
    amap = np.zeros((H, W), np.uint8)
    amap[40:80, 50:80], amap[40:80, 80:110] = 1, 2
    estimate = ObjectEstimate(points_m=pts, labels=labels, labels_present=frozenset({1, 2}),
                              T_world_object=Pose(position_m=(0.0, 0.0, 0.5), quat_wxyz=(1.0, 0.0, 0.0, 0.0)),
                              source="knife")
    angles = np.linspace(-math.pi / 2, math.pi / 2, 181)
    scan = LaserScan(angles_rad=angles, ranges_m=np.where(np.abs(angles) < 0.1, 1.2, np.inf),
                     T_world_scanner=Pose(position_m=(0.0, 0.0, 0.1), quat_wxyz=(1.0, 0.0, 0.0, 0.0)))
    seen = R2HSeen(estimate=estimate, affordance_px=amap, crop_px=(45, 35, 115, 85), model_points_m=blob(seed=1),
                   model_labels=labels, scan=scan, receiver_m=np.array([1.25, 0.0]),
                   handover_location_m=np.array([0.62, 0.0, 1.1]))
    pic = perception_picture(PerceptionSnapshot(frames=(frame(),), detail=seen), PLAN)
    assert pic.image.ndim == 3 and pic.image.dtype == np.uint8
    assert "grasp, cut" in pic.caption and "'knife'" in pic.caption and "receiver at [1.25, 0.0]" in pic.caption
    # before the presentation is planned: no scan panel, and the caption says so
    before = perception_picture(PerceptionSnapshot(frames=(frame(),), detail=R2HSeen(
        estimate=estimate, affordance_px=amap, crop_px=(45, 35, 115, 85))), PLAN)
    assert "no receiver" in before.caption and before.image.shape[0] < pic.image.shape[0]  # one row of panels fewer


def test_dexterous_shows_both_clouds_and_the_chosen_taxonomy():
    obs = DexObservation(hand_points_m=blob(centre=(0.04, 0.0, 0.5)), coarse_object_m=blob(seed=2),
                         object_points_m=blob(n=64, seed=3), high_camera_m=np.zeros(3),
                         hand_box=Box2D(u0=80, v0=40, u1=110, v1=80), object_box=Box2D(u0=60, v0=40, u1=90, v1=80),
                         roi_u=(40, 120), icp_fitness=0.8, timings_s={})
    grasp = DexGrasp(taxonomy="power-sphere", score=0.9, position_m=np.array([0.0, 0.0, 0.4]), rotation=np.eye(3),
                     joints_rad=np.zeros(20), point_m=np.array([0.0, 0.0, 0.5]))
    chosen = ChosenGrasp(grasp=grasp, pose=PLAN.pregrasp, pregrasp=PLAN.pregrasp, path_rad=np.zeros((2, 7)), rank=0)
    snap = PerceptionSnapshot(frames=(frame("dex-low"), frame("dex-high")), detail=obs)
    pic = perception_picture(snap, PLAN, decision=chosen)
    assert "**power-sphere**" in pic.caption and "dex-low and dex-high" in pic.caption
    assert "no grasp was chosen" in perception_picture(snap, None).caption
    # the robot hand is drawn in magenta somewhere on the low camera's panel
    assert (np.abs(pic.image.astype(int) - (255, 0, 255)).sum(axis=2) < 30).any()


def test_parallel_jaw_shows_every_grasp_map_with_the_chosen_pixel():
    maps = np.zeros((4, H, W), np.float32)
    maps[2, 60, 90] = 1.0
    choice = GraspChoice(view=0, candidate=ViewCandidate(pixel=(90, 60), theta_deg=90.0, score=0.97, psi_deg=45.0),
                         grasp=PLAN.pregrasp, surface_m=np.array([0.0, 0.0, 0.5]), jaw_width_m=0.03,
                         image=frame("wrist"), maps=maps, thetas_deg=(0.0, 45.0, 90.0, 135.0))
    pic = perception_picture(PerceptionSnapshot(frames=(frame("wrist"),), detail=choice), PLAN)
    assert "(90, 60) at 90 deg" in pic.caption and "score 0.97" in pic.caption
    # a choice without its maps (an older recording): the plan alone, no failure
    bare = GraspChoice(view=0, candidate=choice.candidate, grasp=PLAN.pregrasp, surface_m=choice.surface_m, jaw_width_m=None)
    assert perception_picture(PerceptionSnapshot(frames=(frame(),), detail=bare), PLAN).image.size


def test_a_snapshot_of_no_family_still_shows_its_frames_and_plan():
    pic = perception_picture(PerceptionSnapshot(frames=(frame("front"), frame("side"))), PLAN)
    assert "front, side" in pic.caption and pic.image.shape[1] > 2 * W


def _outcome(events):
    return EpisodeOutcome(episode_id="e", scene="robot-to-human-hammer", policy="r2h-rule", seed=0,
                          status=EpisodeStatus.SUCCESS, reason="ok", timings=Timings(), max_human_force_n=0.0,
                          events=events)


def test_the_limit_on_the_person_is_not_drawn_over_the_wrist_force():
    pytest.importorskip("matplotlib")
    import matplotlib.pyplot as plt

    events = [(0.0, "perceive"), (0.0, "reach"), (10.09, "present"), (10.09, "present along a straight tool line"),
              (14.7, "the receiver pulls"), (14.7, "open")]
    t = np.linspace(0, 17, 500)
    wrist = 7 + 223 * np.exp(-((t - 14.7) / 0.05) ** 2)  # the receiver's pull: 230 N on the wrist, none on the person
    fig = timeline_figure(t, 0 * t, 35 * (t > 7.6), wrist, _outcome(events), 140.0)
    try:
        strip, human, robot = fig.axes[:3]
        flat = [ln for ln in robot.get_lines() if np.ptp(ln.get_ydata()) == 0 and ln.get_ydata()[0] == 140.0]
        assert not flat and robot.get_ylim()[1] > 230  # no 140 N line by the wrist force, which is on scale
        assert any(ln.get_ydata()[0] == 140.0 for ln in human.get_lines()) and human.get_ylim()[1] > 140
        texts = [x.get_text().strip() for x in strip.texts]
        assert "present / present along a straight tool line" in texts  # whole, not cut at 48 characters
        fig.canvas.draw()
        box = fig.bbox
        renderer = fig.canvas.get_renderer()
        for x in strip.texts:
            b = x.get_window_extent(renderer)
            assert box.x0 <= b.x0 and b.x1 <= box.x1 and box.y0 <= b.y0 and b.y1 <= box.y1, x.get_text()
        # the legends sit beside the panels, never over the phase labels
        for ax in (human, robot):
            assert ax.get_legend().get_window_extent(renderer).x0 >= ax.get_window_extent(renderer).x1
    finally:
        plt.close(fig)
    assert merged_events([(0.0, "a"), (0.1, "b"), (0.5, "c")]) == [(0.0, ["a", "b"]), (0.5, ["c"])]
