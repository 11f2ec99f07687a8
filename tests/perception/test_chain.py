"""The whole chain on a rendered open palm: stages, timings, typed failures, the options."""
import numpy as np
import pytest

from handoverkit.perception.chain import ChainConfig, run_chain
from handoverkit.perception.segmenter import make_segmenter

pytestmark = pytest.mark.sim


def test_the_chain_finds_the_ball_and_times_every_stage(open_palm):
    view = open_palm["front"]
    res = run_chain(view.frame, lambda _rgb: [view.detection], make_segmenter("learned"))
    assert res.ok, res.failure
    assert set(res.timings_ms) == {"keypoints", "hand_pose", "object_mask", "object_points", "box", "total"}
    ball = view.mask("object")
    assert res.object_mask[ball].mean() > 0.5 and ball[res.object_mask].mean() > 0.9
    assert 0.02 < min(res.box.extent_m) and max(res.box.extent_m) < 0.08  # a 4.3 cm golf ball

    options = ChainConfig(refine_hand=True, complete_hidden_side=True)
    again = run_chain(view.frame, lambda _rgb: [view.detection], make_segmenter("learned"), options)
    assert again.ok and "hand_refine" in again.timings_ms
    assert again.box.extent_m[2] >= res.box.extent_m[2] - 1e-9  # completed: never thinner along the normal


def test_no_hand_ends_the_chain_at_the_keypoints_with_a_reason(open_palm):
    res = run_chain(open_palm["front"].frame, lambda _rgb: [])
    assert not res.ok and res.failure[0] == "hand_pose" and "no hand detected" in res.failure[1]
    assert res.hand is None and res.box is None and np.isfinite(res.timings_ms["total"])
