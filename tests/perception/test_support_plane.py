"""Support plane by RANSAC: a tilted table under NaN, zeros, H x W x 1 and an odd size; no plane where there is none."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.perception.support_plane import PlaneFitConfig, clean_depth, fit_support_plane, height_above

K = (120.0, 118.0, 40.3, 30.1)


def _table(h=61, w=83, tilt_deg=15.0, dist_m=0.68):
    """Depth of a plane seen from above, tilted about the camera's x axis: normal (0, -sin, -cos)."""
    t = np.radians(tilt_deg)
    n = np.array([0.0, -np.sin(t), -np.cos(t)])
    v, u = np.mgrid[0:h, 0:w].astype(float)
    rays = np.stack([(u - K[2]) / K[0], (v - K[3]) / K[1], np.ones_like(u)], axis=-1)
    return (dist_m / -(rays @ n)).astype(np.float32), n


def test_fits_a_tilted_table_through_holes_nan_and_clutter():
    depth, n = _table()
    rng = np.random.default_rng(1)
    depth = depth + rng.normal(0, 0.0014, depth.shape).astype(np.float32)  # PrimeSense sigma at 0.7 m
    depth[10:20, 30:45] -= 0.05  # an object 5 cm high
    depth[::7] = 0.0
    depth[:, ::9] = np.nan
    depth[0, 0] = -1.0
    plane = fit_support_plane(depth[:, :, None], K)
    assert plane is not None
    assert np.degrees(np.arccos(abs(np.dot(plane.normal, n)))) < 1.0
    assert plane.offset_m == pytest.approx(0.68, abs=0.003)  # camera's side positive: the camera is 0.68 m above
    assert 0.7 < plane.inlier_fraction <= 1.0 and plane.rms_m < 0.003
    h = height_above(plane, depth, K)
    assert np.isnan(h[0]).all() and np.isnan(h[3, 0])
    assert np.nanmedian(h[11:19, 32:44]) == pytest.approx(0.05 * np.cos(np.radians(15)), abs=0.006)


def test_same_image_same_plane():
    depth, _ = _table()
    assert fit_support_plane(depth, K) == fit_support_plane(depth, K)


def test_no_plane_without_depth_or_without_a_dominant_plane():
    assert fit_support_plane(np.zeros((30, 40), np.float32), K) is None
    assert fit_support_plane(np.full((30, 40), np.nan, np.float32), K) is None
    rough = np.random.default_rng(0).uniform(0.3, 2.0, (40, 50)).astype(np.float32)
    assert fit_support_plane(rough, K) is None


def test_clean_depth_and_bad_input():
    d = clean_depth(np.array([[np.nan, -1.0], [np.inf, 0.5]])[:, :, None])
    assert d.dtype == np.float32 and d.tolist() == [[0.0, 0.0], [0.0, 0.5]]
    with pytest.raises(ConfigError, match="H x W"):
        clean_depth(np.zeros((4, 4, 3)))
    with pytest.raises(ConfigError, match="intrinsics"):
        fit_support_plane(np.ones((30, 30), np.float32), (0.0, 1.0, 1.0, 1.0))
    with pytest.raises(ConfigError, match="min_inlier_fraction"):
        PlaneFitConfig(min_inlier_fraction=0.0)
