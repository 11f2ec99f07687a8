"""The soft open-palm perception (perception.py): sparse frames of a still hand pooled into one box."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose
from handoverkit.core.observations import HandObservation, PointCloud
from handoverkit.pipelines import PIPELINES
from handoverkit.pipelines.soft_open_palm import SoftHandoverConfig


def _sparse_frame(hand_at_m, n_points: int, rng):
    """A frame-like object and a chain result: a hand at `hand_at_m` (camera at the world origin) with
    `n_points` object points in a 6 x 2 cm patch 5 mm above its plane."""
    from types import SimpleNamespace

    from handoverkit.perception.chain import ChainResult

    hand_at = np.asarray(hand_at_m, float)
    hand = HandObservation(keypoints_px=np.zeros((21, 2)), keypoints_camera_m=np.zeros((21, 3)),
                           keypoint_valid=np.ones(21, bool), plane_inlier=np.ones(21, bool), handedness="Right",
                           score=0.9, position_camera_m=hand_at, T_camera_hand=Pose(position_m=tuple(hand_at)),
                           plane_residual_m=0.002)
    pts = hand_at + np.column_stack([rng.uniform(-0.03, 0.03, n_points), rng.uniform(-0.01, 0.01, n_points),
                                     np.full(n_points, 0.005)])
    res = ChainResult(hand=hand, object_points=PointCloud(points_m=pts, frame="camera"))
    return SimpleNamespace(T_world_camera=Pose(position_m=(0.0, 0.0, 0.0))), res


def test_sparse_frames_of_a_still_hand_are_pooled_into_one_box():
    from handoverkit.perception.chain import ChainConfig
    from handoverkit.perception.point_pool import PointPool
    from handoverkit.pipelines.soft_open_palm.perception import SoftPerception

    cfg, rng = SoftHandoverConfig(), np.random.default_rng(0)
    seen = SoftPerception.__new__(SoftPerception)  # no detectors needed: only the pooling
    seen.chain_config = ChainConfig()
    seen.pool = PointPool(below_points=cfg.accumulate_below_points, frames=cfg.accumulate_frames,
                          still_m=cfg.accumulate_hand_still_m)
    assert seen.pooled_box(*_sparse_frame((0, 0, 1.0), 4, rng)) is None  # 4 points: too few for a box
    assert seen.pooled_box(*_sparse_frame((0, 0, 1.002), 4, rng)) is None  # 8
    box = seen.pooled_box(*_sparse_frame((0, 0.003, 1.0), 4, rng))  # 12 points of a hand within 1 cm
    assert box is not None and box.frame == "world"
    assert np.allclose(box.center_m[:2], [0.0, 0.0], atol=0.02) and 0.03 < box.extent_m[0] <= 0.06
    assert seen.pooled_box(*_sparse_frame((0, 0.05, 1.0), 4, rng)) is None  # the hand moved: start again
    assert len(seen.pool.frames) == 1
    assert seen.pooled_box(*_sparse_frame((0, 0.05, 1.0), 60, rng)) is None  # a dense frame: its own box
    assert seen.pool.frames == []
    with pytest.raises(ConfigError, match="accumulate"):
        PIPELINES.get("soft-open-palm").config(accumulate_frames=0)
