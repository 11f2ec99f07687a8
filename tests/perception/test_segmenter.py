"""The learned segmenter (shipped weights) and the model-free one, by name, as in Algorithm 1."""
import numpy as np
import pytest

from handoverkit.perception.hand_pose import estimate_hand_pose
from handoverkit.perception.object_mask import algorithm1_object_mask, cube_region
from handoverkit.perception.segmenter import (
    DEFAULT_WEIGHTS,
    SEGMENTERS,
    LearnedSegmenter,
    SegmenterWeightsError,
    make_segmenter,
)


def _iou(a, b):
    return (a & b).sum() / max((a | b).sum(), 1)


def test_the_segmenters_are_registered():
    assert set(SEGMENTERS.names()) == {"learned", "learned-lite", "model-free"}


def test_the_pretrained_encoder_weights_ship_and_label_a_crop():
    seg = make_segmenter("learned-lite")
    assert seg.config.encoder == "efficientnet-lite0" and seg.weights.name == "segmenter_lite.pt"
    rgb = np.full((96, 96, 3), 90, np.uint8)
    probs = seg.probabilities(rgb, np.full((96, 96), 0.8, np.float32), 0.8)
    assert probs.shape == (96, 96, 3) and np.allclose(probs.sum(-1), 1.0, atol=1e-3)


def test_missing_or_corrupt_weights_raise_a_typed_error_naming_the_command(tmp_path):
    with pytest.raises(SegmenterWeightsError, match="scripts/train_segmenter.py"):
        LearnedSegmenter(tmp_path / "absent.pt")
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    (tmp_path / "bad.json").write_text('{"classes": ["background", "hand", "object"], "net": {}}')
    with pytest.raises(SegmenterWeightsError, match="cannot be loaded"):
        LearnedSegmenter(tmp_path / "bad.pt")


@pytest.fixture(scope="module")
def learned():
    if not DEFAULT_WEIGHTS.is_file():
        pytest.fail(f"the shipped segmenter weights {DEFAULT_WEIGHTS} are missing")
    return LearnedSegmenter()


@pytest.mark.sim
def test_shipped_weights_find_the_held_object_through_algorithm1(open_palm, learned):
    view = open_palm["front"]
    frame, kp = view.frame, view.detection.keypoints_px
    hand = estimate_hand_pose(view.detection, frame)
    region = cube_region(hand, frame.intrinsics)
    ball = view.mask("object") & region.to_mask(frame.depth_m.shape)
    instances = learned.segment(frame.rgb[region.slices], frame.depth_m[region.slices], hand.position_camera_m[2])
    objects = [i for i in instances if i.label == "object"]
    assert objects and all(i.mask.shape == region.shape for i in instances)
    assert [i.label for i in instances].count("hand") == 1
    mask = algorithm1_object_mask(instances, kp, region, frame.depth_m.shape)
    assert _iou(mask, ball) > 0.5
    assert np.array_equal(learned.object_mask(frame, hand), mask)
    # The hand instance covers the hand.
    hand_inst = next(i for i in instances if i.label == "hand")
    assert _iou(hand_inst.mask, view.mask("giver")[region.slices]) > 0.5


@pytest.mark.sim
def test_model_free_segmenter_by_name(open_palm):
    view = open_palm["front"]
    hand = estimate_hand_pose(view.detection, view.frame)
    mask = make_segmenter("model-free").object_mask(view.frame, hand)
    ball = view.mask("object")
    assert (mask & ball).sum() / mask.sum() > 0.9
