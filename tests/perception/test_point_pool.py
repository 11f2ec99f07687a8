"""Points of sparse frames pooled while the anchor stays still (perception/point_pool.py)."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.perception.point_pool import PointPool


def test_sparse_frames_pool_while_the_anchor_stays_and_a_dense_frame_empties_the_pool():
    pool = PointPool(below_points=5, frames=3, still_m=0.01)
    a = np.zeros(3)
    assert pool.add(a, np.ones((2, 3))).shape == (2, 3)
    assert pool.add(a + 0.005, 2 * np.ones((2, 3))).shape == (4, 3)
    assert pool.add(a, 3 * np.ones((2, 3))).shape == (6, 3)
    assert pool.add(a, 4 * np.ones((2, 3))).tolist() == [[2.0] * 3] * 2 + [[3.0] * 3] * 2 + [[4.0] * 3] * 2  # 3 frames kept
    assert pool.add(a + 0.05, 5 * np.ones((1, 3))).tolist() == [[5.0] * 3]  # the anchor moved: only this frame
    assert pool.add(a, np.ones((5, 3))) is None and pool.frames == []  # enough points of its own


def test_a_pool_refuses_settings_it_cannot_keep():
    with pytest.raises(ConfigError, match="frames >= 1"):
        PointPool(below_points=5, frames=0, still_m=0.01)
