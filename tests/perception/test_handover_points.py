"""The dexterous seed's point modules on a rendered multi-finger handover seen by a low-precision
(Kinect v1) and a high-precision (Ensenso N35) camera; ground-truth keypoints stand in for
MediaPipe and the ground-truth object mask for the segmenter, so the modules themselves are tested."""
from dataclasses import replace

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.perception.handover_points import Box2D, coarse_points, giving_hand, object_box, precise_object_points
from handoverkit.perception.hands_mediapipe import HandDetection
from handoverkit.sim.config import CameraMount, GiverConfig, HoldType, SceneConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import ENTITIES, SimWorld, instance_mask

OFFER = (0.55, 0.0, 1.0)
CAMERAS = (CameraMount(name="low", model="kinect-v1", position_m=(0.55, -0.6, 1.15), look_at_m=OFFER),
           CameraMount(name="high", model="ensenso-n35", position_m=(0.45, -0.55, 1.3), look_at_m=OFFER, width_px=640))


@pytest.fixture(scope="module")
def scene():
    world = SimWorld(build_scene(SceneConfig(object="tennis-ball", giver=GiverConfig(hold=HoldType.MULTI_FINGER,
                                                                                      object_position_m=OFFER),
                                             cameras=CAMERAS)), seed=0)
    out = {}
    for cam in ("low", "high"):
        frame, seg = world.render(cam, segmentation=True)
        out[cam] = (frame, instance_mask(world, seg))
    gt = world.ground_truth()
    world.close()
    return out, gt


def _detection(frame, keypoints_world):
    T = frame.T_world_camera
    kp_cam = (keypoints_world - np.asarray(T.position_m)) @ T.rotation
    return HandDetection(keypoints_px=frame.intrinsics.project(kp_cam), keypoints_norm_z=np.zeros(21),
                         handedness="Right", score=0.9)


@pytest.mark.sim
def test_the_idle_hand_is_filtered_out_by_its_distance_to_the_object(scene):
    views, gt = scene
    frame, labels = views["low"]
    giver = _detection(frame, gt.hand_keypoints_m)
    idle = replace(giver, keypoints_px=giver.keypoints_px + np.array([260.0, 150.0]))
    obj = object_box(labels == ENTITIES.index("object"))
    hand, box = giving_hand([idle, giver], obj, frame.depth_m.shape)
    assert hand is giver
    assert box.u0 <= giver.keypoints_px[:, 0].min() and box.u1 >= giver.keypoints_px[:, 0].max()
    with pytest.raises(PerceptionError, match="no hand near the object"):
        giving_hand([idle], obj, frame.depth_m.shape, max_distance_px=50)


@pytest.mark.sim
def test_precise_object_points_are_the_object_and_keep_clear_of_the_hand(scene):
    views, gt = scene
    low, low_labels = views["low"]
    high, high_labels = views["high"]
    obj = object_box(low_labels == ENTITIES.index("object"))
    _, hand_box = giving_hand([_detection(low, gt.hand_keypoints_m)], obj, low.depth_m.shape)
    coarse = coarse_points(low, hand_box, obj)
    assert len(coarse.hand) > 100 and len(coarse.object) > 100
    precise = precise_object_points(high, coarse)
    # Judge each precise point by the high camera's ground truth at its pixel.
    T = high.T_world_camera
    p_cam = (precise.points_m - np.asarray(T.position_m)) @ T.rotation
    px = np.round(high.intrinsics.project(p_cam)).astype(int)
    labels = high_labels[px[:, 1], px[:, 0]]
    on_object = (labels == ENTITIES.index("object")).mean()
    assert len(precise) > 100 and on_object > 0.9
    # None of them within 3 cm of the 256 farthest-point samples of the coarse hand points (the
    # seed's collision margin is taken against that sample, not every hand point).
    from scipy.spatial import cKDTree

    from handoverkit.perception.pointcloud import farthest_point_sampling

    sample = coarse.hand.points_m[farthest_point_sampling(coarse.hand.points_m, 256)]
    d, _ = cKDTree(sample).query(precise.points_m)
    assert d.min() >= 0.03 - 1e-9
    centre = np.asarray(gt.object_pose.position_m)
    assert np.linalg.norm(precise.points_m.mean(axis=0) - centre) < 0.04


def test_bad_boxes_and_empty_masks_are_refused():
    with pytest.raises(ConfigError):
        Box2D(u0=10, v0=10, u1=10, v1=20)
    with pytest.raises(PerceptionError, match="empty"):
        object_box(np.zeros((4, 4), dtype=bool))
    with pytest.raises(PerceptionError, match="no hand detected"):
        giving_hand([], Box2D(u0=0, v0=0, u1=2, v1=2), (4, 4))
