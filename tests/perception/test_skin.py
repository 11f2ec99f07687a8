import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, SensorError
from handoverkit.perception.skin import SkinThresholds, rgb_to_ycbcr, skin_mask


def test_ycbcr_matches_opencv_and_thresholds_are_inclusive():
    import cv2

    rgb = np.random.default_rng(0).integers(0, 256, (20, 30, 3), dtype=np.uint8)
    ycrcb = cv2.cvtColor(rgb, cv2.COLOR_RGB2YCrCb).astype(float)
    ours = rgb_to_ycbcr(rgb)
    np.testing.assert_allclose(ours[..., [0, 2, 1]], ycrcb, atol=1.0)
    colours = np.array([[[222, 179, 148], [255, 255, 255], [40, 40, 200], [60, 60, 60]]], dtype=np.uint8)
    assert skin_mask(colours).tolist() == [[True, False, False, False]]  # skin, white, blue, grey
    with pytest.raises(ConfigError):
        SkinThresholds(cr_min=180, cr_max=170)
    with pytest.raises(SensorError):
        skin_mask(np.zeros((4, 4), np.uint8))


@pytest.mark.sim
def test_rendered_hand_is_skin_and_ball_and_floor_are_not(open_palm):
    v = open_palm["front"]
    m = skin_mask(v.frame.rgb, SkinThresholds(opening_px=3))
    hand, ball = v.mask("giver"), v.mask("object")
    floor = v.mask("floor")
    assert m[hand].mean() > 0.7  # most of the giver's hand and forearm (the sleeve is not skin)
    assert m[ball].mean() < 0.05 and m[floor].mean() < 0.05
