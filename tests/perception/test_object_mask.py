import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.perception.hand_pose import estimate_hand_pose
from handoverkit.perception.object_mask import (
    CUBE_SIDE_M,
    ImageRegion,
    InstanceMask,
    algorithm1_object_mask,
    cube_corners_camera,
    cube_region,
    model_free_object_mask,
    object_cloud,
)

SHAPE = (40, 60)
REGION = ImageRegion(u0=10, v0=5, u1=50, v1=35)


def _rect(u0, v0, u1, v1):
    m = np.zeros(SHAPE, bool)
    m[v0:v1, u0:u1] = True
    return m


# 21 keypoints in a 7 x 3 grid inside the rectangle u in [12, 26), v in [8, 20).
KEYPOINTS = np.array([[12 + 2 * i, 8 + 4 * j] for i in range(7) for j in range(3)], dtype=float)


def test_algorithm1_keeps_object_masks_and_drops_a_hand_labelled_as_object():
    obj = _rect(30, 10, 40, 20)
    hand_as_object = _rect(11, 7, 27, 21)  # holds all 21 keypoints: the hand, misclassified
    partly = _rect(11, 7, 19, 21)  # holds 12 keypoints (< 15): kept as object
    out = algorithm1_object_mask([InstanceMask(mask=obj, label="cup"), InstanceMask(mask=hand_as_object, label="cup"),
                                  InstanceMask(mask=_rect(0, 0, 5, 5), label="cup"),  # outside the region
                                  InstanceMask(mask=_rect(11, 7, 27, 21), label="hand")],
                                 KEYPOINTS, REGION, SHAPE)
    assert np.array_equal(out, obj)
    out = algorithm1_object_mask([InstanceMask(mask=partly, label="bottle")], KEYPOINTS, REGION, SHAPE)
    assert np.array_equal(out, partly)


def test_algorithm1_falls_back_to_the_inverse_hand_mask_and_accepts_crops():
    hand = _rect(11, 7, 27, 21)
    crop = hand[REGION.slices]
    for inst in (InstanceMask(mask=hand, label="hand"), InstanceMask(mask=crop, label="hand")):
        out = algorithm1_object_mask([inst], KEYPOINTS, REGION, SHAPE)
        assert np.array_equal(out, REGION.to_mask(SHAPE) & ~hand)
        assert out.sum() == 40 * 30 - 16 * 14
    assert not algorithm1_object_mask([], KEYPOINTS, REGION, SHAPE).any()
    with pytest.raises(ConfigError, match="crop"):
        algorithm1_object_mask([InstanceMask(mask=np.ones((3, 3), bool), label="hand")], KEYPOINTS, REGION, SHAPE)


@pytest.mark.sim
def test_rendered_scene_object_masks_points_and_model_free_option(open_palm):
    view = open_palm["front"]
    frame, det = view.frame, view.detection
    hand = estimate_hand_pose(det, frame)
    region = cube_region(hand, frame.intrinsics)
    # The region holds the whole hand and the ball, and is far smaller than the image.
    kp = det.keypoints_px
    assert (kp[:, 0] >= region.u0).all() and (kp[:, 0] < region.u1).all()
    assert (kp[:, 1] >= region.v0).all() and (kp[:, 1] < region.v1).all()
    assert region.shape[0] * region.shape[1] < 0.3 * frame.depth_m.size
    assert np.ptp(cube_corners_camera(hand) @ hand.T_camera_hand.rotation, axis=0) == pytest.approx([CUBE_SIDE_M] * 3)
    ball, giver = view.mask("object"), view.mask("giver")
    # A stand-in segmenter from the simulator's ground truth, hand also misreported as an object.
    instances = [InstanceMask(mask=ball, label="sports ball"), InstanceMask(mask=giver, label="person"),
                 InstanceMask(mask=giver, label="frisbee")]
    mask = algorithm1_object_mask(instances, kp, region, frame.depth_m.shape)
    assert np.array_equal(mask, ball & region.to_mask(ball.shape))
    cloud = object_cloud(frame, mask, hand)
    assert len(cloud) > 200 and cloud.frame == "front"
    # The model-free mask: almost only ball pixels (it misses the ball's rim near the palm).
    free = model_free_object_mask(frame, hand)
    precision, recall = (free & ball).sum() / free.sum(), (free & ball).sum() / ball.sum()
    assert precision > 0.9 and recall > 0.5


@pytest.mark.sim
def test_a_skin_coloured_object_keeps_its_pixels_high_above_the_palm(open_palm):
    from dataclasses import replace

    from handoverkit.perception.object_mask import ModelFreeConfig
    from handoverkit.perception.skin import skin_mask

    view = open_palm["front"]
    hand = estimate_hand_pose(view.detection, view.frame)
    ball = view.mask("object")
    rgb = view.frame.rgb.copy()
    rgb[ball] = (205, 150, 125)  # a brown plush toy's colour: skin in YCbCr
    assert skin_mask(rgb)[ball].all()
    frame = replace(view.frame, rgb=rgb)
    seed_rule = model_free_object_mask(frame, hand, ModelFreeConfig(skin_max_height_m=0.5))
    kept = model_free_object_mask(frame, hand)
    assert (seed_rule & ball).sum() == 0  # every skin-coloured pixel taken for hand
    assert (kept & ball).sum() > 50 and (kept & ~ball).sum() < 0.1 * kept.sum()
