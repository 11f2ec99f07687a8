"""`evaluate affordance DIR`: figures per affordance, a picture per image, one-line errors with exit 2."""
import json

import numpy as np
import pytest

from handoverkit.cli.main import main

cv2 = pytest.importorskip("cv2")
pytest.importorskip("torch")


@pytest.fixture(scope="module")
def weights(small_affordance_weights):
    return small_affordance_weights


def _folder(root):
    for k, (h, w) in enumerate(((50, 50), (37, 61))):  # odd sizes, as real crops are
        d = root / f"mug_{k:02d}"
        d.mkdir(parents=True)
        cv2.imwrite(str(d / f"mug_{k:02d}_0001_rgb.jpg"), np.random.default_rng(k).integers(0, 255, (h, w, 3), np.uint8))
        ranks = np.zeros((h, w, 7), np.uint8)
        ranks[5:20, 5:20, 3] = 1  # contain
        ranks[20:30, 5:20, 6] = 1  # wrap-grasp
        np.save(d / f"mug_{k:02d}_0001_label_rank.npy", ranks)
    (root / "mug_09").mkdir()
    cv2.imwrite(str(root / "mug_09" / "mug_09_0001_rgb.jpg"), np.zeros((9, 9, 3), np.uint8))  # no labels


def test_scores_a_folder_and_writes_pictures(tmp_path, weights, capsys):
    _folder(tmp_path / "data")
    assert main(["evaluate", "affordance", str(tmp_path / "data"), "--weights", weights, "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr()
    assert "contain" in out.out and "wrap-grasp" in out.out and "mean" in out.out and "mug_09" in out.err
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["summary"]["images"] == 2 and summary["summary"]["skipped"] == 1
    assert 0.0 <= summary["summary"]["mean_f1"] <= 1.0
    assert sorted(p.name for p in (tmp_path / "o" / "images").iterdir()) == ["mug_00__mug_00_0001.png",
                                                                         "mug_01__mug_01_0001.png"]


def test_bad_input_is_one_line_and_exit_2(tmp_path, weights, capsys):
    assert main(["evaluate", "affordance", str(tmp_path / "nope"), "--weights", weights]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("handoverkit: error: no folder")
    (tmp_path / "empty").mkdir()
    assert main(["evaluate", "affordance", str(tmp_path / "empty"), "--weights", weights]) == 2
    assert "holds no labelled image" in capsys.readouterr().err
    assert main(["evaluate", "affordance", str(tmp_path / "empty"), "--weights", str(tmp_path / "w.pt")]) == 2
    assert "are missing" in capsys.readouterr().err


def test_depth_beside_the_images_names_parts_by_shape(tmp_path, weights, capsys):
    _folder(tmp_path / "data")
    depth = np.full((50, 50), 700, np.uint16)
    depth[:10] = 0  # missing depth, as a real sensor leaves it
    cv2.imwrite(str(tmp_path / "data" / "mug_00" / "mug_00_0001_depth.png"), depth)
    cv2.imwrite(str(tmp_path / "data" / "mug_01" / "mug_01_0001_depth.png"), np.zeros((5, 5), np.uint16))  # wrong size
    assert main(["evaluate", "affordance", str(tmp_path / "data"), "--weights", weights, "--focal-px", "600"]) == 0
    assert "parts named by shape in depth: on, focal 600 px; 2 images" in capsys.readouterr().out
    assert main(["evaluate", "affordance", str(tmp_path / "data"), "--weights", weights, "--no-geometry"]) == 0
    assert "parts named by shape in depth: off" in capsys.readouterr().out
    assert main(["evaluate", "affordance", str(tmp_path / "data"), "--weights", weights, "--focal-px", "-3"]) == 2
    assert "focal_px must be a positive number" in capsys.readouterr().err
