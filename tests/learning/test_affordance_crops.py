"""Object crops of renders and the camera randomisation."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.learning.affordance_crops import (
    CropConfig,
    crop_square,
    geometric,
    object_boxes,
    photometric,
    sample_crop,
)


def _labels():
    lab = np.zeros((120, 160), np.uint8)
    lab[20:40, 10:30] = 1  # an object of two touching parts
    lab[40:60, 10:30] = 4
    lab[80:100, 100:150] = 2  # another, apart
    lab[5, 150] = 3  # a speck: too small to learn from
    return lab


def test_boxes_merge_touching_parts_and_skip_specks():
    boxes = object_boxes(_labels(), min_px=50)
    assert sorted(boxes) == [(10, 20, 30, 60), (100, 80, 150, 100)]


def test_crops_are_square_at_the_training_size_and_keep_labels_nearest():
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
    lab = _labels()
    x, y = sample_crop(rgb, lab, (10, 20, 30, 60), CropConfig(size_px=64), rng)
    assert x.shape == (64, 64, 3) and y.shape == (64, 64) and set(np.unique(y)) <= {0, 1, 2, 3, 4}
    assert (y == 1).any() and (y == 4).any()
    # a crop reaching past the image's edge is mirrored, not black
    edge = crop_square(rgb, 0.0, 0.0, 40.0, 32, nearest=False)
    assert edge.shape == (32, 32, 3) and edge[:8, :8].std() > 10


def test_photometric_keeps_shape_and_type_and_changes_the_image():
    rng = np.random.default_rng(1)
    rgb = rng.integers(0, 255, (64, 64, 3), dtype=np.uint8)
    out = photometric(rgb, rng)
    assert out.shape == rgb.shape and out.dtype == np.uint8 and np.abs(out.astype(int) - rgb).mean() > 1


def test_geometric_moves_image_and_labels_together():
    rng = np.random.default_rng(2)
    rgb = np.zeros((32, 32, 3), np.uint8)
    rgb[:4, :4] = 255
    lab = (rgb[..., 0] > 0).astype(np.uint8)
    for _ in range(6):
        x, y = geometric(rgb, lab, rng)
        assert np.array_equal(x[..., 0] > 0, y > 0)


def test_crop_config_is_validated():
    with pytest.raises(ConfigError, match="multiple of 32"):
        CropConfig(size_px=100)
    with pytest.raises(ConfigError, match="tight_margin"):
        CropConfig(tight_margin=(0.5, 1.0))
