"""The affordance renders: shapes, labels from the parts' affordances, manifest, resuming, splits."""
import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import json

import numpy as np
import pytest

from handoverkit.core.affordance import AFFORDANCE_ID, UMD_AFFORDANCES
from handoverkit.core.errors import ConfigError
from handoverkit.learning.affordance_data import (
    AffordanceDataConfig,
    affordance_lut,
    build_affordance_scene,
    generate_dataset,
    load_dataset,
    place_objects,
    random_cameras,
)
from handoverkit.sim.affordance_instances import category_instance, instance_rng

TINY = AffordanceDataConfig(samples=5, seed=1, width_px=64, height_px=48, render_width_px=160, views_per_scene=3,
                            shard_size=3)


@pytest.mark.sim
def test_tiny_data_set_shapes_labels_manifest_and_resume(tmp_path):
    manifest = generate_dataset(tmp_path, TINY, progress=False)
    d = load_dataset(tmp_path, depth=True)
    assert d["rgb"].shape == (5, 48, 64, 3) and d["rgb"].dtype == np.uint8 and d["rgb"].std() > 10
    assert d["labels"].shape == (5, 48, 64) and d["labels"].dtype == np.uint8
    assert d["depth_m"].shape == (5, 48, 64) and np.nanmax(d["depth_m"].astype(float)) > 0.3
    assert set(np.unique(d["labels"])) <= set(range(len(UMD_AFFORDANCES))) and (d["labels"] > 0).any()
    assert manifest["complete"] and manifest["count"] == 5 and manifest["shards"] == ["shard_000.npz", "shard_001.npz"]
    assert manifest == json.loads((tmp_path / "manifest.json").read_text()) and manifest["classes"] == list(UMD_AFFORDANCES)
    # resumable: a lost shard is drawn again, identically; the one still there is kept
    before = np.load(tmp_path / "shard_001.npz")["rgb"]
    (tmp_path / "shard_001.npz").unlink()
    generate_dataset(tmp_path, TINY, progress=False)
    assert np.array_equal(np.load(tmp_path / "shard_001.npz")["rgb"], before)
    with pytest.raises(ConfigError, match="another config"):
        generate_dataset(tmp_path, AffordanceDataConfig(samples=6, width_px=64, height_px=48), progress=False)


@pytest.mark.sim
def test_labels_are_the_parts_affordances_and_objects_lie_on_the_table():
    rng = np.random.default_rng(0)
    hammer = category_instance("hammer", instance_rng("train", 0))
    objects = place_objects([hammer], rng)
    assert len(objects) == 1 and abs(objects[0].position_m[2] - 0.75 - hammer.bottom_offset_m) < 1e-9
    model = build_affordance_scene(objects, random_cameras(objects, TINY, rng), TINY, rng)
    lut = affordance_lut(model, objects)
    for g in range(model.ngeom):
        name = model.geom(g).name
        if name.startswith("object/"):
            part = next(p for p in hammer.parts if p.name == name.split("/", 1)[1])
            assert lut[g] == AFFORDANCE_ID[part.affordance.value]
        else:
            assert lut[g] == 0  # robot, table, floor
    assert {int(v) for v in lut} == {0, AFFORDANCE_ID["grasp"], AFFORDANCE_ID["pound"]}


def test_config_is_checked():
    with pytest.raises(ConfigError, match="split"):
        AffordanceDataConfig(split="val")
    with pytest.raises(ConfigError, match="multiple of 16"):
        AffordanceDataConfig(width_px=100)


@pytest.mark.sim
def test_umd_vessel_faces_label_a_cups_inside_contain_and_outside_wrap_grasp(monkeypatch):
    import handoverkit.learning.affordance_data as ad

    config = AffordanceDataConfig(samples=2, width_px=160, height_px=120, render_width_px=320, closeup_prob=1.0,
                                  table_camera_prob=0.0, distance_range_m=(0.35, 0.5), views_per_scene=4,
                                  objects_per_scene=(1, 1), umd_vessel_faces=True)
    monkeypatch.setattr(ad, "category_instance", lambda _category, rng: category_instance("cup", rng))
    views = ad.scene_samples(config, np.random.default_rng(3))
    seen = set().union(*(set(np.unique(v["labels"])) for v in views))
    assert {AFFORDANCE_ID["contain"], AFFORDANCE_ID["wrap-grasp"]} <= seen
    # from above a cup shows more of its inside than a side view: every view sees its outside
    assert all((v["labels"] == AFFORDANCE_ID["wrap-grasp"]).any() for v in views if (v["labels"] > 0).any())
