"""The dexterous-ahg pipeline (seed 002): its registration and configuration, its perception helpers,
and one episode end to end on the rendered two-camera scene."""
import numpy as np
import pytest

from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.effector import EffectorKind
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.pipelines import PIPELINES
from handoverkit.pipelines.dexterous_ahg import DexterousAhgConfig
from handoverkit.pipelines.dexterous_points import roi_columns
from handoverkit.sim.scenes import SCENES


def test_registered_for_the_dexterous_hand():
    entry = PIPELINES.get("dexterous-ahg")
    assert entry.effector_kind is EffectorKind.DEXTEROUS
    assert entry.default_config().model == "ahg-sim"


@pytest.mark.parametrize("override", ["model=no-such-weights", "giver_side=behind", "approach_filter_deg=200",
                                      "pregrasp_m=0", "max_planning_failures=0", "segmenter=yolo"])
def test_bad_configuration_is_a_config_error(override):
    with pytest.raises(ConfigError):
        PIPELINES.get("dexterous-ahg").build(overrides=(override,))


def test_the_same_camera_twice_is_refused():
    with pytest.raises(ConfigError, match="two different cameras"):
        DexterousAhgConfig(low_camera="dex-low", high_camera="dex-low")


def test_the_region_of_interest_is_half_the_image_around_the_offer():
    k = CameraIntrinsics(width_px=640, height_px=480, fx_px=500.0, fy_px=500.0, cx_px=319.5, cy_px=239.5)
    frame = RGBDFrame(rgb=np.zeros((480, 640, 3), np.uint8), depth_m=np.ones((480, 640), np.float32), intrinsics=k,
                      T_world_camera=Pose(position_m=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0)),
                      camera_name="low", timestamp_s=0.0)
    assert roi_columns(frame, np.array([0.0, 0.0, 1.0]), 0.5) == (160, 480)  # centred on the optical axis
    assert roi_columns(frame, np.array([0.5, 0.0, 1.0]), 0.5) == (320, 640)  # kept inside the image
    assert roi_columns(frame, np.array([-0.5, 0.0, 1.0]), 0.5) == (0, 320)


def test_a_hand_missed_in_the_whole_crop_is_looked_for_in_windows_per_region():
    """The low camera's stream goes through perception/hand_search.py, one memory per region of
    interest: a hand the detector misses at the crop's scale is found in a zoomed window."""
    from handoverkit.perception.hands_mediapipe import HandDetection
    from handoverkit.pipelines.dexterous_ahg import DexterousAhg

    calls = []

    def small_crops_only(rgb):
        calls.append(rgb.shape[:2])
        if rgb.shape[1] > 320:
            return []
        kp = np.tile([[20.0, 30.0]], (21, 1))
        return [HandDetection(keypoints_px=kp, keypoints_norm_z=np.zeros(21), handedness="Right", score=0.9)]

    strategy = DexterousAhg()
    strategy.detector = type("D", (), {"detect": staticmethod(small_crops_only)})()
    strategy.searches = {}
    crop = np.zeros((576, 320 + 1, 3), np.uint8)
    found = strategy._detect(crop, (0, 321))
    assert found and calls[0] == (576, 321) and len(calls) >= 2  # the whole crop, then a window
    assert strategy._detect(crop, (300, 621)) and set(strategy.searches) == {(0, 321), (300, 621)}


@pytest.mark.episode
@pytest.mark.sim
def test_one_episode_perceives_plans_approaches_and_closes_on_the_ball():
    """Rendered frames of both cameras, AHG-Net, RRT-Connect, the taxonomy's closure on the ball,
    the hold sensed, the release, the carry to the goal: the whole handover."""
    scene = "dexterous-ur5e-tennis-ball"
    spine = {}

    def make():
        # ahg-small: on a ball inside the giver's fist the synthetic-label net took seeds 0-5 of this
        # scene, the default ahg-sim one of them (docs/dexterous.md); this test is the chain, not the net
        spine["policy"] = PIPELINES.get("dexterous-ahg").build(overrides=("model=ahg-small",))
        return spine["policy"]

    out = run_episode(EpisodeSpec(scene_name=scene, scene=SCENES.get(scene), seed=2, max_sim_s=25.0), make)
    phases = [name for _, name in out.events]
    assert out.status is EpisodeStatus.SUCCESS, out.reason
    assert {"approach", "close"} <= set(phases), phases
    closed = next(e for e in phases if e.startswith("closed:"))
    assert int(closed.split()[1]) >= 2, closed  # at least thumb and one finger stopped on the ball
    strategy = spine["policy"].strategy
    plan = strategy.trace[-1]
    assert plan["plan"]["after_filter"] < plan["plan"]["predicted"]  # the approach filter removed some
    approach = np.array(plan["approach"])
    assert np.degrees(np.arccos(approach @ np.array(plan["toward_robot"]))) >= 85.0
    assert set(strategy.timings_s) == {"input", "points", "filter", "net"}
    assert all(v > 0 for v in strategy.timings_s.values())
