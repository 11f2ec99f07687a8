"""Parts renamed by their shape in depth: plates, blades, domes and dishes on a table at 0.7 m."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.perception.affordance_geometry import PartGeometryConfig, name_by_shape, part_shape, refine_by_geometry

SCOOP, POUND, SUPPORT, CUT, GRASP = 3, 5, 6, 2, 1
H = W = 120


def _scene(part_px: tuple[slice, slice], bump_m: float = 0.0, noise_m: float = 0.0005, seed: int = 0):
    """(depth, mask): a table 0.72 m away and a part 2 cm in front of it, its centre raised by
    `bump_m` (> 0 towards the camera) on a paraboloid over the part."""
    rng = np.random.default_rng(seed)
    depth = np.full((H, W), 0.72, np.float32)
    mask = np.zeros((H, W), bool)
    mask[part_px] = True
    v, u = np.nonzero(mask)
    cv, cu = v.mean(), u.mean()
    rv, ru = max(np.ptp(v), 1) / 2, max(np.ptp(u), 1) / 2
    r2 = ((v - cv) / rv) ** 2 + ((u - cu) / ru) ** 2
    depth[v, u] = 0.70 - bump_m * np.clip(1 - r2, 0, 1)
    return (depth + rng.normal(0, noise_m, depth.shape)).astype(np.float32), mask


@pytest.mark.parametrize("region, bump_m, before, after", [
    ((slice(40, 80), slice(30, 90)), 0.0, SCOOP, SUPPORT),    # a flat plate: a turner's blade
    ((slice(54, 66), slice(10, 110)), 0.0, SCOOP, CUT),       # flat and 8x longer than wide: a blade
    ((slice(40, 80), slice(40, 80)), 0.012, SCOOP, POUND),    # a dome towards the camera: a head
    ((slice(40, 80), slice(40, 80)), -0.012, SUPPORT, SCOOP),  # a dish: a spoon's bowl
])
def test_a_part_is_renamed_by_its_shape(region, bump_m, before, after):
    depth, mask = _scene(region, bump_m)
    labels = np.where(mask, before, 0).astype(np.uint8)
    out = refine_by_geometry(labels, depth)
    assert np.all(out[mask] == after)
    assert np.all(out[~mask] == 0)


def test_only_scoop_pound_and_support_parts_are_renamed():
    depth, mask = _scene((slice(40, 80), slice(30, 90)))
    for kept in (GRASP, CUT, 4, 7):
        labels = np.where(mask, kept, 0).astype(np.uint8)
        assert np.array_equal(refine_by_geometry(labels, depth), labels)


def test_a_part_without_enough_depth_keeps_its_name():
    depth, mask = _scene((slice(40, 80), slice(40, 80)), bump_m=0.012)
    depth[mask] = np.nan
    labels = np.where(mask, SCOOP, 0).astype(np.uint8)
    assert np.array_equal(refine_by_geometry(labels, depth), labels)
    depth[mask] = 0.0
    assert np.array_equal(refine_by_geometry(labels, depth), labels)


def test_each_part_is_judged_alone():
    depth, plate = _scene((slice(10, 50), slice(10, 50)))
    dome_depth, dome = _scene((slice(70, 110), slice(70, 110)), bump_m=0.012, seed=1)
    depth[dome] = dome_depth[dome]
    labels = np.where(plate | dome, SCOOP, 0).astype(np.uint8)
    out = refine_by_geometry(labels, depth)
    assert np.all(out[plate] == SUPPORT) and np.all(out[dome] == POUND)


def test_shape_figures_are_in_metres():
    depth, mask = _scene((slice(40, 80), slice(40, 80)), bump_m=-0.012, noise_m=0.0)
    shape = part_shape(mask, depth, 525.0)
    assert -0.012 < shape.dish_m < -0.004  # centre ring against rim ring: part of the full 12 mm
    assert 0.9 < shape.aspect < 1.2


def test_a_mixed_surface_keeps_the_networks_name():
    cfg = PartGeometryConfig()
    from handoverkit.perception.affordance_geometry import PartShape

    rough_but_level = PartShape(scatter_m=0.01, dish_m=0.0, aspect=1.5)
    assert name_by_shape(rough_but_level, POUND, cfg) == POUND
    assert name_by_shape(rough_but_level, SUPPORT, cfg) == SUPPORT


def test_bad_input_is_refused_with_its_sizes():
    with pytest.raises(ConfigError, match=r"labels \(10, 10\) and depth \(10, 12\)"):
        refine_by_geometry(np.zeros((10, 10), np.uint8), np.zeros((10, 12), np.float32))
    with pytest.raises(ConfigError, match="focal_px must be a positive number"):
        PartGeometryConfig(focal_px=0.0)
    with pytest.raises(ConfigError, match="min_part_px"):
        PartGeometryConfig(min_part_px=3)
