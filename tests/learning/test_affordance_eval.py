"""Scoring a segmenter on a folder of labelled images (UMD layout)."""
from pathlib import Path

import cv2
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.learning.affordance_eval import evaluate_folder, find_samples, read_labels


class _Config:
    depth_input = False


class _Fixed:
    """A segmenter that answers a given map (the truth, or a shifted copy of it)."""

    config = _Config()

    def __init__(self, answer):
        self.answer = answer

    def segment(self, rgb, depth_m=None, *, focal_px=None):
        return self.answer(rgb)


def _sample(folder: Path, name: str, ids: np.ndarray) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(folder / f"{name}_rgb.jpg"), np.full((*ids.shape, 3), 90, np.uint8))
    ranks = np.zeros((*ids.shape, 7), np.uint8)
    for k in range(1, 8):
        ranks[..., k - 1][ids == k] = 1
    ranks[..., 6][ids == 1] = 2  # a secondary affordance: not the pixel's label
    np.save(folder / f"{name}_label_rank.npy", ranks)


def _truth():
    ids = np.zeros((40, 40), np.uint8)
    ids[5:20, 5:35] = 1
    ids[20:35, 5:35] = 2
    return ids


def test_ranks_read_as_primary_labels_and_id_maps_pass(tmp_path):
    _sample(tmp_path / "a", "knife_01_0001", _truth())
    assert np.array_equal(read_labels(tmp_path / "a" / "knife_01_0001_label_rank.npy"), _truth())
    np.save(tmp_path / "bad.npy", np.zeros((4, 4, 3)))
    with pytest.raises(ConfigError, match="accepted: H x W x 7"):
        read_labels(tmp_path / "bad.npy")


def test_perfect_answers_score_one_and_a_wrong_one_less(tmp_path):
    _sample(tmp_path / "a", "knife_01_0001", _truth())
    _sample(tmp_path / "b", "knife_03_0002", _truth())
    (tmp_path / "c").mkdir()
    cv2.imwrite(str(tmp_path / "c" / "orphan_rgb.png"), np.zeros((8, 8, 3), np.uint8))
    perfect = evaluate_folder(tmp_path, _Fixed(lambda rgb: _truth()))
    s = perfect["summary"]
    assert s["images"] == 2 and s["mean_f1"] == 1.0 and s["f1_grasp"] == 1.0 and "f1_scoop" not in s
    assert s["mean_fwb"] > 0.99 and len(perfect["problems"]) == 1 and "orphan" in perfect["problems"][0]
    swapped = evaluate_folder(tmp_path, _Fixed(lambda rgb: np.where(_truth() == 1, 2, np.where(_truth() == 2, 1, 0))))
    assert swapped["summary"]["mean_f1"] == 0.0


def test_a_folder_without_labelled_images_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="no folder"):
        find_samples(tmp_path / "missing")
    with pytest.raises(ConfigError, match="holds no labelled image"):
        find_samples(tmp_path)


def test_renders_are_segmented_a_crop_per_object_as_the_pipeline_does():
    from handoverkit.learning.affordance_eval import evaluate_renders, segment_objects_as_pipeline

    truth = np.zeros((60, 80), np.uint8)
    truth[10:20, 10:30] = 1
    truth[40:50, 50:70] = 4
    crops = []

    class _Crop:
        config = _Config()

        def segment(self, rgb, depth_m=None, *, focal_px=None):
            crops.append(rgb.shape[:2])
            return np.full(rgb.shape[:2], 2, np.uint8)

    rgb = np.zeros((60, 80, 3), np.uint8)
    pred = segment_objects_as_pipeline(_Crop(), rgb, truth)
    assert len(crops) == 2 and all(h == w or min(h, w) < 40 for h, w in crops)  # square unless clipped
    assert (pred[truth > 0] == 2).all() and (pred[0, 79] == 0)
    s = evaluate_renders(rgb[None], truth[None], _Crop())
    assert s["images"] == 1 and s["f1_grasp"] == 0.0
