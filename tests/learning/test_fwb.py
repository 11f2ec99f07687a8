"""Weighted F-measure on hand-made maps: perfect 1, empty 0, shifted in between and worse with the shift."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.learning.fwb import FwbAccumulator, fwb_per_affordance, weighted_fmeasure


def _square(shift: int = 0, size: int = 40, side: int = 12) -> np.ndarray:
    m = np.zeros((size, size), bool)
    m[14:14 + side, 14 + shift:14 + side + shift] = True
    return m


def test_perfect_empty_and_shifted_maps():
    gt = _square()
    assert weighted_fmeasure(gt, gt) == pytest.approx(1.0)
    assert weighted_fmeasure(np.zeros_like(gt), gt) == 0.0
    scores = [weighted_fmeasure(_square(s), gt) for s in (1, 3, 6)]
    assert 0.0 < scores[-1] < scores[1] < scores[0] < 1.0


def test_far_false_alarms_cost_more_than_near_ones():
    gt = _square()
    near, far = gt.copy(), gt.copy()
    near[14:26, 26:28] = True  # two columns just right of the square
    far[14:26, 37:39] = True  # as many pixels, far away
    assert weighted_fmeasure(far, gt) < weighted_fmeasure(near, gt) < 1.0


def test_soft_maps_empty_truth_and_bad_input():
    gt = _square()
    assert weighted_fmeasure(0.5 * gt, gt) == pytest.approx(2 * 0.5 / 1.5, abs=0.02)  # half recall, full precision
    assert np.isnan(weighted_fmeasure(gt, np.zeros_like(gt)))
    with pytest.raises(ConfigError):
        weighted_fmeasure(gt[:10], gt)
    with pytest.raises(ConfigError):
        weighted_fmeasure(2.0 * gt, gt)


def test_per_affordance_average_over_images_holding_it():
    g1 = np.zeros((40, 40), np.uint8)
    g1[5:15, 5:15], g1[20:30, 20:30] = 1, 2
    g2 = np.zeros((40, 40), np.uint8)
    g2[10:20, 10:20] = 1
    p2 = np.zeros_like(g2)
    res = fwb_per_affordance([g1, p2], [g1, g2])
    assert res["grasp"] == pytest.approx(0.5) and res["cut"] == pytest.approx(1.0)
    assert res["grasp_images"] == 2 and res["cut_images"] == 1 and np.isnan(res["scoop"])
    assert res["mean"] == pytest.approx(0.75)
    with pytest.raises(ConfigError):
        FwbAccumulator().add(g1, g1[:5])
