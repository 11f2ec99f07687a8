import json

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, ObservationError, TooFewPointsError
from handoverkit.core.geometry import quat_to_matrix
from handoverkit.learning.ahg.model import AhgConfig, build_ahg
from handoverkit.learning.ahg.predict import (
    SHIPPED_WEIGHTS,
    WEIGHTS_DIR,
    estimate_normals,
    load_model,
    predict_grasps,
    resample_indices,
)
from handoverkit.learning.ahg.train import main


def _hemisphere(n, r=0.04, seed=0):
    """The camera-facing half of a sphere: points and outward normals."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v[:, 2] = -np.abs(v[:, 2])
    return 0.5 + r * v, v


@pytest.fixture(scope="module")
def model():
    return build_ahg().eval()


@pytest.mark.parametrize("n", [300, 100])
def test_predict_any_cloud_size(model, n):
    pts, nrm = _hemisphere(n)
    pred = predict_grasps(model, pts, nrm, max_candidates=40)
    assert pred.points_m.shape == (256, 3) and pred.score.shape == (256, 5) and pred.joints_rad.shape == (256, 5, 20)
    assert pred.quat_wxyz.shape == (256, 5, 4) and (pred.quat_wxyz[..., 0] >= 0).all()
    assert np.array_equal(pred.points_m, pts[pred.source_index])
    assert len(set(pred.source_index.tolist())) == min(n, 256)  # down: FPS picks distinct points; up: all of them
    c = pred.candidates
    assert len(c) == 40 and all(a.score >= b.score for a, b in zip(c, c[1:]))
    assert len({(x.point_index, x.taxonomy) for x in c}) == 40 and {x.taxonomy for x in c} <= set(pred.taxonomies)
    best = c[0]
    assert np.allclose(best.position_m, pts[best.point_index] - best.depth_m * nrm[best.point_index], atol=1e-6)
    assert best.joints_rad.shape == (20,) and abs(np.linalg.norm(best.quat_wxyz) - 1) < 1e-5
    assert predict_grasps(model, pts, nrm, min_score=1.01).candidates == ()


def test_ablation_model_predicts_one_head_set():
    pred = predict_grasps(build_ahg(AhgConfig(per_taxonomy=False)), *_hemisphere(300))
    assert pred.taxonomies == ("any",) and pred.score.shape == (256, 1)


def test_estimated_normals_point_out_of_a_sphere(model):
    pts, nrm = _hemisphere(400)
    est = estimate_normals(pts)
    assert np.median((est * nrm).sum(1)) > 0.98
    toward_camera = estimate_normals(pts, viewpoint_m=[0.5, 0.5, 0.0])
    assert np.median((toward_camera * nrm).sum(1)) > 0.98
    pred = predict_grasps(model, pts)  # normals=None: estimated
    assert np.median((pred.normals * nrm[pred.source_index]).sum(1)) > 0.98
    assert resample_indices(5, 12).tolist() == [0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1]
    big, _ = _hemisphere(9000)
    idx = resample_indices(9000, 256, big)  # strided to 4096 first, then FPS
    assert len(set(idx.tolist())) == 256 and idx.max() < 9000
    # FPS spreads the samples: their nearest-neighbour gaps beat a random choice's
    gap = lambda p: np.sort(np.linalg.norm(p[:, None] - p[None], axis=-1), axis=1)[:, 1].min()  # noqa: E731
    assert gap(big[idx]) > 2 * gap(big[np.random.default_rng(0).choice(9000, 256, replace=False)])


@pytest.mark.parametrize("points, normals, error, message", [
    (np.zeros((300, 2)), None, ObservationError, "points must be N x 3, got shape (300, 2)"),
    ([["a", 1, 2]], None, ObservationError, "points must be an N x 3 array of numbers"),
    (np.full((300, 3), np.nan), None, ObservationError, "non-finite"),
    (np.zeros((10, 3)), None, TooFewPointsError, "at least 16 object points, got 10"),
    (np.random.default_rng(0).random((300, 3)), np.ones((200, 3)), ObservationError, "normals must match points"),
    (np.random.default_rng(0).random((300, 3)), np.zeros((300, 3)), ObservationError, "zero-length"),
])
def test_bad_input_gives_one_line_errors(model, points, normals, error, message):
    with pytest.raises(error) as exc:
        predict_grasps(model, points, normals)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_bad_model_reference():
    with pytest.raises(ConfigError, match="accepted: ahg-small"):
        load_model("no-such-net")


def test_train_cli_rejects_bad_input_in_one_line(tmp_path, capsys):
    assert main(["--data", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "no manifest.json" in err and "\n" not in err
    assert main(["--synthetic", "4", "--epochs", "0"]) == 2
    assert "epochs, batch-size and threads must be >= 1" in capsys.readouterr().err
    assert main(["--synthetic", "1"]) == 2
    assert capsys.readouterr().err.strip() == "error: --synthetic needs >= 2 samples (train and validation), got 1"


def test_train_cli_runs_and_records_provenance(tmp_path, synth_dir):
    out = tmp_path / "net.pt"
    args = ["--data", str(synth_dir), "--data-only", "--epochs", "1", "--out", str(out), "--no-taxonomy"]
    assert main(args) == 0
    side = json.loads(out.with_suffix(".pt.json").read_text())
    assert side["config"]["per_taxonomy"] is False and side["data"] == f"{synth_dir} (24 samples, frame object)"
    assert side["train_samples"] + side["val_samples"] == 24
    assert side["command"].startswith("python -m handoverkit.learning.ahg.train --data")
    assert {"train_seconds", "val_metrics", "epochs"} <= set(side) and "any" in side["val_metrics"]
    assert predict_grasps(load_model(out), *_hemisphere(300)).taxonomies == ("any",)


@pytest.mark.skipif(not (WEIGHTS_DIR / SHIPPED_WEIGHTS["ahg-small"]).is_file(), reason="weights not trained yet")
def test_shipped_weights_load_small_and_documented():
    path = WEIGHTS_DIR / SHIPPED_WEIGHTS["ahg-small"]
    assert path.stat().st_size < 3e6
    side = json.loads(path.with_suffix(".pt.json").read_text())
    assert side["command"].startswith("scripts/train_ahg.py") and side["train_seconds"] <= 15 * 60
    assert set(side["val_metrics"]) >= {"large_wrap", "all"}
    pts, nrm = _hemisphere(300)
    pred = predict_grasps(load_model("ahg-small"), pts, nrm)
    assert np.isfinite(pred.score).all()
    # a sphere of 8 cm: the trained net prefers the precision sphere and the large wrap, approaching
    # against the surface normal
    top = pred.candidates[:20]
    assert {c.taxonomy for c in top} <= {"precision_sphere", "large_wrap"}
    approach = np.array([quat_to_matrix(c.quat_wxyz)[:, 2] for c in top])
    cos = (approach * -nrm[[c.point_index for c in top]]).sum(1)
    assert np.median(cos) > np.cos(np.radians(10))
