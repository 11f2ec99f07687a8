"""The Fed-HANet pipelines (seed 001): one episode each on a rendered scene with an untrained
micro HANet (the mechanics, not accuracy), the config's validation, the missing-depth retry on a
synthetic frame, and the narrow-side jaw-width check."""
from types import SimpleNamespace

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from handoverkit.bench.episode import EpisodeSpec, run_episode  # noqa: E402
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame  # noqa: E402
from handoverkit.core.errors import ConfigError  # noqa: E402
from handoverkit.core.geometry import Pose  # noqa: E402
from handoverkit.learning.hanet.model import HANetConfig, build_hanet  # noqa: E402
from handoverkit.pipelines.fed_hanet import (  # noqa: E402
    FedHANetConfig,
    FedHANetFPP,
    FedHANetFPPConfig,
    FedHANetMV,
    finger_pinch_report,
)
from handoverkit.pipelines.fed_hanet.views import (  # noqa: E402
    ViewCandidate,
    camera_pose_looking_at,
    depth_at,
)
from handoverkit.pipelines.registry import PIPELINES  # noqa: E402
from handoverkit.sim.scenes import SCENES  # noqa: E402


@pytest.fixture(scope="module")
def micro():
    torch.manual_seed(0)
    torch.set_num_threads(1)
    return build_hanet(HANetConfig(backbone="micro")).eval()


def _episode(strategy, scene):
    spec = EpisodeSpec(scene_name=scene, scene=SCENES.get(scene), seed=0, max_sim_s=10.0)
    return run_episode(spec, lambda: strategy)


def _check_plan(strategy):
    plans = [t for t in strategy.trace if "pregrasp_m" in t]
    for p in plans:  # the seed's pre-grasp: 4 cm before the target, along the approach
        assert np.linalg.norm(np.subtract(p["grasp_m"], p["pregrasp_m"])) == pytest.approx(0.04, abs=1e-6)
        assert p["psi_deg"] in (0.0, 22.5, 45.0, 67.5, 90.0) and p["theta_deg"] in (0.0, 45.0, 90.0, -45.0)
    return plans


@pytest.mark.episode
@pytest.mark.sim
def test_fpp_tours_five_views_then_approaches_closed_loop(micro):
    s = FedHANetFPP(model=micro)
    out = _episode(s, "pinch-banana")
    assert out.reason  # an untrained net: the status is not the point, the mechanics below are
    views = [v for v in s.visited if "candidates" in v]
    assert [v["psi_deg"] for v in views] == [90.0, 67.5, 45.0, 22.5, 0.0]
    assert all(0 < v["candidates"] <= s.config.top_k for v in views)
    cams = np.array([v["camera_m"] for v in views])
    assert np.linalg.norm(np.diff(cams, axis=0), axis=1).min() > 0.05  # the arm really carried the camera around
    assert len(_check_plan(s)) == 1
    events = [e for _, e in out.events]
    assert "reach" in events and "approach" in events
    gaps = np.diff(s.updates)  # closed loop: re-predicted at 10 Hz of motion time while approaching
    assert len(s.updates) >= 5 and gaps.max() <= 0.1 + 1e-6
    report = finger_pinch_report(out)
    assert report["max_human_force_n"] == round(out.max_human_force_n, 2)
    assert report["no_finger_pinched"] == (out.max_human_force_n < report["pinch_force_n"])


@pytest.mark.episode
@pytest.mark.sim
def test_mv_views_are_virtual_and_the_arm_stays_home_while_looking(micro):
    # an untrained net's pixels fall anywhere: the finger gates (test_fed_grasp.py) would leave none
    s = FedHANetMV(FedHANetConfig(avoid_hand=False), model=micro)
    out = _episode(s, "side-box")
    assert out.reason  # an untrained net: the status is not the point, the mechanics below are
    assert [v["psi_deg"] for v in s.views] == [0.0, 22.5, 45.0, 67.5, 90.0]
    assert all(v["valid_px"] > 500 and 0 < v["candidates"] <= s.config.top_k for v in s.views)
    assert len({tuple(np.round(v["camera_m"], 3)) for v in s.views}) == 5
    plans = _check_plan(s)
    assert len(plans) == 1  # the jaws fit across the chosen side (the box is 5 x 12 x 16 cm, the jaws open 8 cm)
    assert plans[0]["jaw_width_m"] is not None and plans[0]["jaw_width_m"] < 0.08
    reach_t = next(t for t, e in out.events if e == "reach")
    assert reach_t < 0.1  # one frame of each camera: no arm motion for viewing


def test_both_pipelines_are_registered_with_their_config():
    assert PIPELINES.get("fed-hanet-mv").config is FedHANetConfig
    assert PIPELINES.get("fed-hanet-fpp").config is FedHANetFPPConfig
    assert FedHANetFPPConfig().spine.perception_period_s == 0.0  # its observe() drives the wrist camera's tour


@pytest.mark.parametrize("change", [dict(pregrasp_m=0.0), dict(psi_deg=(0.0, 120.0)), dict(psi_deg=()),
                                    dict(weights="resnet"), dict(freeze_within_m=0.05), dict(top_k=0),
                                    dict(closed_loop_hz=-1.0), dict(view_elevation_deg=80.0),
                                    dict(missing_depth_retries=-1)])
def test_bad_config_is_refused(change):
    with pytest.raises(ConfigError):
        FedHANetConfig(**change)


def test_missing_weights_fail_with_the_path():
    s = FedHANetMV(FedHANetConfig(weights="/nonexistent/fed.pt"))
    robot = SimpleNamespace(base_pose=lambda: Pose(position_m=(0, 0, 0)), tool_pose=lambda: Pose(position_m=(0, 0, 1)))
    with pytest.raises(ConfigError, match="nonexistent"):
        s.start(robot, None)


def _synthetic_frame():
    k = CameraIntrinsics(width_px=64, height_px=48, fx_px=60.0, fy_px=60.0, cx_px=31.5, cy_px=23.5)
    depth = np.full((48, 64), 0.3, np.float32)
    depth[20:30, 25:35] = 0.0  # a shiny patch: no reading
    cam = camera_pose_looking_at(np.array([0.0, 0.0, 1.3]), np.array([0.3, 0.0, 1.0]))
    return RGBDFrame(rgb=np.zeros((48, 64, 3), np.uint8), depth_m=depth, intrinsics=k, T_world_camera=cam)


def test_missing_depth_at_the_target_moves_2cm_closer_then_gives_up():
    frame = _synthetic_frame()
    assert depth_at(frame.depth_m, 30, 25) is None and depth_at(frame.depth_m, 5, 5) == pytest.approx(0.3)
    s = FedHANetFPP(model=object())
    s.task = None
    s.located, s.retries, s.best, s.choice = True, 0, None, None
    s.visited, s.trace, s.infer_s = [], [], []
    start_cam = frame.T_world_camera
    s.queue = [(45.0, start_cam)]
    # predict_grasps drops pixels without depth; the best pixel of all has none here
    s.predict = lambda *a: ([], ViewCandidate(pixel=(30, 25), theta_deg=0.0, score=0.9, psi_deg=45.0))
    robot = SimpleNamespace(camera=lambda name: SimpleNamespace(read=lambda: frame),
                            effector=SimpleNamespace(max_aperture_m=0.08))
    s._look(robot, 45.0)
    moved = np.subtract(s.queue[0][1].position_m, start_cam.position_m)
    assert np.linalg.norm(moved) == pytest.approx(0.02) and s.retries == 1
    ray = frame.T_world_camera.rotation @ np.array([(30 - 31.5) / 60, (25 - 23.5) / 60, 1.0])
    assert moved @ ray / np.linalg.norm(ray) == pytest.approx(0.02)  # toward the target, along its ray
    s._look(robot, 45.0)
    assert s.retries == 2 and len(s.queue) == 1
    s._look(robot, 45.0)  # retries spent: the view is done, with no target from it
    assert s.queue == [] and s.best is None and s.visited[-1]["chosen"] is False
