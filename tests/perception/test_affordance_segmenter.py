"""The shipped affordance segmenter on a rendered robot-to-human scene; any image size; clear errors."""
import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import json
import shutil

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.perception.affordance_segmenter import (
    DEFAULT_WEIGHTS,
    TRAIN_COMMAND,
    AffordanceSegmenter,
    AffordanceWeightsError,
)

pytest.importorskip("torch")


@pytest.fixture(scope="module")
def segmenter():
    return AffordanceSegmenter()


@pytest.fixture(scope="module")
def table_frame():
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.scenes import SCENES
    from handoverkit.sim.world import ENTITIES, SimWorld, instance_mask

    world = SimWorld(build_scene(SCENES.get("robot-to-human-hammer")), seed=0)
    try:
        frame, seg = world.render("table", noise=True, segmentation=True)
        return frame, instance_mask(world, seg) == ENTITIES.index("object")
    finally:
        world.close()


@pytest.mark.sim
def test_shipped_weights_label_the_object_on_the_table(segmenter, table_frame):
    frame, object_px = table_frame
    assert frame.rgb.shape == (480, 640, 3) and object_px.sum() > 500
    labels = segmenter.segment(frame.rgb, frame.depth_m)
    assert labels.shape == (480, 640) and labels.dtype == np.uint8 and labels.max() < 8
    assert (labels[object_px] > 0).mean() > 0.5  # most of the hammer gets an affordance
    assert (labels[~object_px] > 0).mean() < 0.1  # and little of the rest (measured: 5 % false alarms)


@pytest.mark.sim
def test_any_image_size(segmenter, table_frame):
    rgb = np.pad(table_frame[0].rgb, ((0, 1), (0, 3), (0, 0)), mode="edge")
    for h, w in ((37, 53), (481, 643), (2, 2)):
        out = segmenter.segment(np.ascontiguousarray(rgb[:h, :w]))
        assert out.shape == (h, w) and out.dtype == np.uint8


@pytest.mark.sim
def test_bad_inputs_are_clear_errors(segmenter, table_frame):
    rgb = table_frame[0].rgb
    with pytest.raises(ConfigError, match="uint8"):
        segmenter.segment(rgb.astype(np.float32))
    with pytest.raises(ConfigError, match="H x W x 3"):
        segmenter.segment(rgb[..., 0])
    with pytest.raises(ConfigError, match="depth_m"):
        segmenter.segment(rgb, np.zeros((10, 10), np.float32))
    with pytest.raises(ConfigError, match="depth_m"):
        segmenter.segment(rgb, np.zeros(rgb.shape[:2], np.uint16))


def test_missing_and_broken_weights_say_how_to_make_them(tmp_path):
    with pytest.raises(AffordanceWeightsError, match="scripts/train_affordance.py"):
        AffordanceSegmenter(tmp_path / "none.pt")
    assert "train_affordance.py" in TRAIN_COMMAND
    shutil.copy(DEFAULT_WEIGHTS.with_suffix(".json"), tmp_path / "bad.json")
    (tmp_path / "bad.pt").write_bytes(b"not a state dict")
    with pytest.raises(AffordanceWeightsError, match="cannot be loaded"):
        AffordanceSegmenter(tmp_path / "bad.pt")
    meta = json.loads(DEFAULT_WEIGHTS.with_suffix(".json").read_text())
    assert meta["command"].startswith(TRAIN_COMMAND) and "fwb_mean" in meta["test"]
    assert DEFAULT_WEIGHTS.stat().st_size < 2_000_000


def test_given_depth_a_part_is_named_by_its_shape(segmenter, monkeypatch):
    """The network's "scoop" on a flat plate becomes support with depth, stays scoop without it
    or with `geometry=None`."""
    logits = np.full((8, 64, 64), -5.0, np.float32)
    logits[0] = 0.0
    logits[3, 20:44, 12:52] = 5.0  # a 24 x 40 px part the net calls scoop
    monkeypatch.setattr(segmenter, "logits", lambda rgb, depth_m=None: logits)
    rgb = np.zeros((64, 64, 3), np.uint8)
    depth = np.full((64, 64), 0.70, np.float32) + np.random.default_rng(0).normal(0, 5e-4, (64, 64)).astype(np.float32)
    assert set(np.unique(segmenter.segment(rgb))) == {0, 3}
    assert set(np.unique(segmenter.segment(rgb, depth))) == {0, 6}
    assert segmenter.reads_depth
    monkeypatch.setattr(segmenter, "geometry", None)
    assert set(np.unique(segmenter.segment(rgb, depth))) == {0, 3}
