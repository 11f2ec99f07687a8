import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, SensorError
from handoverkit.perception.hands_mediapipe import HandDetection, MediaPipeHands
from handoverkit.sim.config import CameraMount, GiverConfig, HoldType, SceneConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld

# A pinch offered frontally with the hand rolled 30 degrees, seen from the giver's palm side by a
# camera low at the table's front-left edge, about 0.7 m from the palm. Nearby camera placements
# (+-10 degrees, +-0.1 m) are detected too, so the test does not hang on one lucky pixel.
PALM_VIEW_CAMERA = CameraMount(name="palmview", model="realsense-d435", position_m=(0.30, -0.55, 0.82),
                               look_at_m=(0.647, 0.044, 0.943), width_px=640)


@pytest.fixture(scope="module")
def hands():
    with MediaPipeHands() as h:
        yield h


def _project(frame, points_world):
    T = frame.T_world_camera.matrix
    return frame.intrinsics.project((points_world - T[:3, 3]) @ T[:3, :3])


@pytest.mark.sim
def test_detects_the_simulated_giver_hand_seen_from_the_palm_side(hands):
    built = build_scene(SceneConfig(object="marker", giver=GiverConfig(hold=HoldType.PINCH, roll_deg=30.0),
                                    cameras=(PALM_VIEW_CAMERA,)))
    world = SimWorld(built, seed=0)
    try:
        frame, _ = world.render("palmview", noise=False)
        gt = world.ground_truth()
        # The camera is on the palm's side: the palm normal (-y of the palm frame) points at it.
        normal = -gt.palm_pose.rotation[:, 1]
        to_camera = np.asarray(frame.T_world_camera.position_m) - gt.palm_pose.position_m
        assert normal @ to_camera / np.linalg.norm(to_camera) > 0.5
        gt_px = _project(frame, gt.hand_keypoints_m)
        assert np.all((gt_px >= 0) & (gt_px < [frame.intrinsics.width_px, frame.intrinsics.height_px]))
        detections = hands.detect(frame.rgb)
    finally:
        world.close()
    assert detections, "MediaPipe found no hand"
    diag = np.linalg.norm(gt_px.max(axis=0) - gt_px.min(axis=0))
    errors = [np.linalg.norm(d.keypoints_px - gt_px, axis=1).mean() for d in detections]
    assert min(errors) < 0.2 * diag
    det = detections[int(np.argmin(errors))]
    assert isinstance(det, HandDetection)
    assert det.keypoints_px.shape == (21, 2) and det.keypoints_norm_z.shape == (21,)
    assert det.handedness in ("Left", "Right") and 0.0 <= det.score <= 1.0


@pytest.mark.parametrize("bad", [
    np.zeros((48, 64, 3), dtype=np.float32),  # wrong dtype
    np.zeros((48, 64), dtype=np.uint8),  # grey
    np.zeros((48, 64, 4), dtype=np.uint8),  # RGBA
    np.zeros((8, 8, 3), dtype=np.uint8),  # too small
    [[[0, 0, 0]]],  # not an array
])
def test_invalid_images_raise_sensor_error(hands, bad):
    with pytest.raises(SensorError):
        hands.detect(bad)


def test_blank_image_has_no_hands_and_closed_detector_refuses(hands):
    assert hands.detect(np.full((120, 160, 3), 127, dtype=np.uint8)) == []
    h = MediaPipeHands(max_num_hands=1)
    h.close()
    h.close()  # closing twice is harmless
    with pytest.raises(SensorError):
        h.detect(np.zeros((64, 64, 3), dtype=np.uint8))


def test_invalid_settings_raise_config_error():
    with pytest.raises(ConfigError):
        MediaPipeHands(min_detection_confidence=1.5)
    with pytest.raises(ConfigError):
        MediaPipeHands(model_complexity=2)
