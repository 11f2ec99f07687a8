"""Domain randomisation changes what cameras see, reproducibly, and never the ground truth."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.randomize import RandomizationConfig, procedural_texture, randomize_appearance, randomize_config
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld

BASE = SceneConfig(object="banana")


def _frame(seed: int | None):
    config = BASE
    rng = np.random.default_rng(seed)
    if seed is not None:
        config = randomize_config(BASE, rng)
    world = SimWorld(build_scene(config), seed=0)
    if seed is not None:
        randomize_appearance(world.model, rng)
    frame, seg = world.render("front", noise=False, segmentation=True)
    gt = world.ground_truth()
    world.close()
    return frame, seg, gt, config


@pytest.mark.sim
def test_the_same_seed_gives_the_same_images_and_another_seed_different_ones():
    a, _, _, _ = _frame(5)
    b, _, _, _ = _frame(5)
    c, _, _, _ = _frame(6)
    assert np.array_equal(a.rgb, b.rgb)
    assert np.abs(a.rgb.astype(int) - c.rgb.astype(int)).mean() > 10


@pytest.mark.sim
def test_poses_vary_within_bounds_and_the_ground_truth_follows_them():
    plain, _, gt0, _ = _frame(None)
    frame, seg, gt, config = _frame(7)
    rc = RandomizationConfig()
    for before, after in zip(BASE.cameras, config.cameras):
        assert np.abs(np.subtract(before.position_m, after.position_m)).max() <= rc.camera_position_m + 1e-9
    moved = np.subtract(config.giver.object_position_m, BASE.giver.object_position_m)
    assert 0 < np.abs(moved).max() <= rc.hand_position_m + 1e-9
    assert np.allclose(gt.object_pose.position_m, config.giver.object_position_m, atol=0.02)
    assert (seg >= 0).any() and not np.array_equal(frame.T_world_camera.position_m, plain.T_world_camera.position_m)


def test_textures_are_images_of_the_requested_size():
    img = procedural_texture(64, 32, np.random.default_rng(0))
    assert img.shape == (32, 64, 3) and img.dtype == np.uint8


def test_bad_ranges_are_refused():
    with pytest.raises(ConfigError, match="hand_roll_deg"):
        RandomizationConfig(hand_roll_deg=90)
    with pytest.raises(ConfigError, match="light_intensity_range"):
        RandomizationConfig(light_intensity_range=(0.8, 0.2))
