"""The segmenter's data set: shapes, labels that agree with the simulator's ground truth, manifest."""
import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import json

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.learning.segmentation_data import (
    CLASSES,
    SegmentationDataConfig,
    generate_dataset,
    ground_truth_hand,
    labels_from_entities,
    load_dataset,
    load_depth,
    render_sample,
    resize_crop,
)
from handoverkit.perception.object_mask import cube_region
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import ENTITIES, SimWorld, instance_mask

SMALL = SegmentationDataConfig(samples=5, seed=3, size_px=64, views_per_scene=8, render_widths_px=(160,), shard_size=2)


@pytest.mark.sim
def test_generated_shards_have_the_right_shapes_labels_and_manifest(tmp_path):
    manifest = generate_dataset(tmp_path, SMALL, progress=False)
    rgb, labels, scene, loaded = load_dataset(tmp_path)
    assert rgb.shape == (5, 64, 64, 3) and rgb.dtype == np.uint8
    assert labels.shape == (5, 64, 64) and labels.dtype == np.uint8 and scene.shape == (5,)
    assert set(np.unique(labels)) <= {0, 1, 2} and (labels == 1).any() and (labels == 2).any()
    assert manifest == loaded == json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["seed"] == 3 and manifest["count"] == 5 and manifest["classes"] == list(CLASSES)
    assert len(manifest["shards"]) == 3 and manifest["scenes"] >= 1
    assert rgb.std() > 10  # rendered images, not blank
    depth, hand_depth = load_depth(tmp_path)
    assert depth.shape == (5, 64, 64) and hand_depth.shape == (5,)
    assert np.all((hand_depth > 0.2) & (hand_depth < 2.0)) and (depth > 0).mean() > 0.2  # beyond range reads 0


@pytest.mark.sim
def test_parallel_generation_writes_every_part_with_distinct_scenes(tmp_path):
    data = SegmentationDataConfig(samples=4, seed=5, size_px=32, views_per_scene=4, render_widths_px=(128,), shard_size=10)
    manifest = generate_dataset(tmp_path, data, progress=False, jobs=2)
    rgb, labels, scene, _ = load_dataset(tmp_path)
    assert manifest["count"] == len(rgb) == 4 and len(manifest["shards"]) == 2
    assert set(scene[:2]).isdisjoint(scene[2:])  # the two parts never share a scene id
    with pytest.raises(ConfigError, match="jobs"):
        generate_dataset(tmp_path, data, jobs=0)


@pytest.mark.sim
def test_a_view_is_the_hand_cube_crop_with_ground_truth_labels():
    world = SimWorld(build_scene(SCENES.get("pinch-banana")), seed=0)
    try:
        data = SegmentationDataConfig(size_px=96, crop_jitter_m=0.0)
        sample = render_sample(world, "front", data, np.random.default_rng(0))
        frame, seg = world.render("front", noise=False, segmentation=True)
        hand = ground_truth_hand(world, frame)
        region = cube_region(hand, frame.intrinsics)
        entities = instance_mask(world, seg)
    finally:
        world.close()
    assert sample["rgb"].shape == (96, 96, 3) and sample["labels"].shape == (96, 96)
    assert np.array_equal(sample["labels"], resize_crop(labels_from_entities(entities), region, 96, nearest=True))
    # The crop holds the whole hand's keypoints and the banana; its labels are the simulator's.
    kp = hand.keypoints_px
    assert (kp[:, 0] >= region.u0).all() and (kp[:, 0] < region.u1).all()
    crop = entities[region.slices]
    for name, cls in (("giver", "hand"), ("object", "object")):
        frac = (crop == ENTITIES.index(name)).mean()
        assert frac > 0.01
        assert (sample["labels"] == CLASSES.index(cls)).mean() == pytest.approx(frac, abs=0.01)
    # Hand and object pixels differ in colour as the scene paints them (skin vs yellow banana).
    rgb = sample["rgb"].reshape(-1, 3).astype(float)
    banana, skin = rgb[sample["labels"].ravel() == 2].mean(0), rgb[sample["labels"].ravel() == 1].mean(0)
    assert banana[1] > banana[2] + 40 and skin[0] > skin[2]


def test_config_is_validated():
    with pytest.raises(ConfigError, match="size_px"):
        SegmentationDataConfig(size_px=100)
    with pytest.raises(ConfigError, match="distance_range_m"):
        SegmentationDataConfig(distance_range_m=(1.0, 0.4))
