"""HANet inference: maps at any frame size, grasp candidates (order, separation, depth holes, pose)."""
import json

import numpy as np
import pytest
import torch

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import quat_to_matrix
from handoverkit.learning.hanet.model import HANetConfig, build_hanet, save_hanet
from handoverkit.learning.hanet.predict import (
    SHIPPED_WEIGHTS,
    WEIGHTS_DIR,
    candidate_pose,
    graspable_maps,
    load_model,
    predict_grasps,
    resolve_weights,
)

K = (100.0, 100.0, 30.0, 20.0)


@pytest.fixture(scope="module")
def micro():
    torch.manual_seed(0)
    return build_hanet(HANetConfig(backbone="micro")).eval()


def _frame(h=37, w=53, seed=0):
    rng = np.random.default_rng(seed)
    return rng.integers(0, 255, (h, w, 3), dtype=np.uint8), (0.3 + 0.2 * rng.random((h, w))).astype(np.float32)


def test_maps_at_any_size_and_batch(micro):
    rgb, depth = _frame()
    maps = graspable_maps(micro, rgb, depth)
    assert maps.shape == (4, 37, 53) and maps.dtype == np.float32
    assert 0.0 <= maps.min() and maps.max() <= 1.0
    batch = graspable_maps(micro, np.stack([rgb, rgb]), np.stack([depth, depth]))
    assert batch.shape == (2, 4, 37, 53)
    np.testing.assert_allclose(batch[0], maps, atol=1e-5)


def test_cpu_backbone_runs_at_its_input_size_and_upsamples():
    model = build_hanet(HANetConfig()).eval()
    assert model.config.backbone == "cpu" and model.config.spec.input_size_px == (160, 120)
    rgb, depth = _frame(480, 640)
    maps = graspable_maps(model, rgb, depth)
    assert maps.shape == (4, 480, 640)
    # the same frame at the net's own size gives the same maps, subsampled (up to interpolation)
    small = graspable_maps(model, rgb[1::4, 1::4], depth[1::4, 1::4])
    assert small.shape == (4, 120, 160)
    assert abs(float(maps.mean()) - float(small.mean())) < 0.05


def test_candidates_best_first_separated_and_skip_missing_depth(micro):
    h, w = 40, 60
    rgb = np.zeros((h, w, 3), np.uint8)
    depth = np.full((h, w), 0.5, np.float32)
    maps = np.zeros((4, h, w), np.float32)
    maps[1, 10, 10] = 0.9  # theta 45
    maps[2, 10, 12] = 0.8  # too close to the first
    maps[0, 30, 40] = 0.7
    maps[3, 5, 50] = 0.95  # the best, but no depth within reach: dropped
    depth[:, 44:] = np.nan
    depth[0:12, 40:44] = 0.0
    maps[0, 25, 20] = 0.6
    depth[24:27, 19:22] = 0.0  # a hole at the pixel: the nearest valid depth (0.4 m, next pixel) is used
    depth[25, 21] = 0.4
    out = predict_grasps(micro, rgb, depth, K, top_k=3, min_separation_px=8, maps=maps)
    assert [c.pixel for c in out] == [(10, 10), (40, 30), (20, 25)]
    assert [c.theta_deg for c in out] == [45.0, 0.0, 0.0]
    assert [c.score for c in out] == pytest.approx([0.9, 0.7, 0.6])
    assert out[2].position_m[2] == pytest.approx(0.4)
    assert all(c.psi_deg is None for c in out)
    assert predict_grasps(micro, rgb, np.full((h, w), np.nan, np.float32), K, maps=maps) == []


def test_pose_approaches_along_the_ray_and_closes_across_theta():
    p, q = candidate_pose(80.0, 20.0, 0.5, 90.0, K)
    assert p == pytest.approx([0.25, 0.0, 0.5])
    R = quat_to_matrix(q)
    np.testing.assert_allclose(R[:, 2], p / np.linalg.norm(p), atol=1e-9)
    assert R[:, 1] == pytest.approx([0.0, -1.0, 0.0], abs=1e-9)  # theta 90 = image up = camera -y
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
    _, q0 = candidate_pose(30.0, 20.0, 0.5, 45.0, K)  # on the optical axis: closing in the image plane
    assert quat_to_matrix(q0)[:, 1] == pytest.approx([np.sqrt(0.5), -np.sqrt(0.5), 0.0], abs=1e-9)


def test_real_model_candidates_lie_in_the_image_with_depth(micro):
    rgb, depth = _frame(31, 47, seed=2)
    depth[::3] = 0.0
    out = predict_grasps(micro, rgb, depth, (60.0, 60.0, 23.0, 15.0), top_k=5, min_separation_px=4)
    assert 1 <= len(out) <= 5
    assert [c.score for c in out] == sorted((c.score for c in out), reverse=True)
    for c in out:
        u, v = c.pixel
        assert 0 <= u < 47 and 0 <= v < 31 and c.position_m[2] > 0.29
        assert abs(np.linalg.norm(c.quat_wxyz) - 1) < 1e-9


@pytest.mark.parametrize("kwargs, msg", [({"top_k": 0}, "top_k"), ({"min_separation_px": -1}, "top_k")])
def test_bad_arguments(micro, kwargs, msg):
    rgb, depth = _frame()
    with pytest.raises(ConfigError, match=msg):
        predict_grasps(micro, rgb, depth, K, **kwargs)
    with pytest.raises(ConfigError, match="intrinsics"):
        predict_grasps(micro, rgb, depth, (0.0, 1.0, 2.0, 3.0))
    with pytest.raises(ConfigError, match="depth must be"):
        predict_grasps(micro, rgb, depth[:-1], K)


def test_weights_by_name_or_path(tmp_path, micro):
    assert resolve_weights("fed-hanet") == WEIGHTS_DIR / SHIPPED_WEIGHTS["fed-hanet"]
    with pytest.raises(ConfigError, match="neither a shipped name"):
        resolve_weights(tmp_path / "none.pt")
    path = save_hanet(tmp_path / "m.pt", micro)
    assert load_model(path).config.backbone == "micro"
    (tmp_path / "m.pt.json").write_text(json.dumps({"format": "handoverkit-hanet-weights/1",
                                                     "config": {"backbone": "cpu", "depth_only": False,
                                                                "thetas_deg": [0, 45, 90, -45]}}))
    with pytest.raises(ConfigError, match="does not hold weights of a cpu HANet"):
        load_model(path)


@pytest.mark.parametrize("name", sorted(SHIPPED_WEIGHTS))
def test_shipped_weights_load_and_are_small(name):
    path = resolve_weights(name)
    assert path.is_file(), f"{path} is missing (scripts/train_hanet.py makes it)"
    assert path.stat().st_size < 5e6
    meta = json.loads(path.with_suffix(".pt.json").read_text())
    assert "command" in meta and meta["train_seconds"] > 0
    model = load_model(name)
    assert model.config.backbone == "cpu" and model.config.depth_only == (name == "fed-hanet-depth")


def _gated_scene():
    """A 120 x 160 overhead table 0.65 m away (5 mm a pixel) with a 4 x 4 cm box 3 cm high."""
    depth = np.full((120, 160), 0.65, np.float32)
    depth[56:65, 76:85] = 0.62
    return np.full((120, 160, 3), 120, np.uint8), depth, (131.0, 131.0, 79.5, 59.5)


def test_depth_quality_gates_candidates_onto_the_object(micro):
    from handoverkit.grasping.depth_quality import depth_quality

    rgb, depth, k = _gated_scene()
    q = depth_quality(depth, k, micro.config.thetas_deg)
    maps = np.zeros((4, 120, 160), np.float32)
    maps[:, 5:15, 5:15] = 0.9  # the net's favourite is the table corner
    maps[0, 60, 80] = 0.2
    cands = predict_grasps(micro, rgb, depth, k, maps=maps, quality=q, top_k=5, min_separation_px=3)
    assert cands and cands[0].pixel == (80, 60) and cands[0].source == "hanet"
    assert all(q.gate.max(axis=0)[c.pixel[1], c.pixel[0]] > 0 for c in cands)
    assert predict_grasps(micro, rgb, depth, k, maps=maps, top_k=1)[0].pixel != (80, 60)  # no gate: as before


def test_flat_maps_fall_back_to_the_geometric_grasp(micro):
    from handoverkit.grasping.depth_quality import depth_quality

    rgb, depth, k = _gated_scene()
    q = depth_quality(depth, k, micro.config.thetas_deg)
    maps = np.full((4, 120, 160), 0.3, np.float32)
    best = predict_grasps(micro, rgb, depth, k, maps=maps, quality=q, top_k=3)[0]
    assert best.source == "geometry" and best.pixel == q.fallback[0].pixel
    assert 76 <= best.pixel[0] < 85 and 56 <= best.pixel[1] < 65
    assert best.position_m[2] == pytest.approx(0.62)


def test_gate_without_objects_gives_no_candidate_and_must_match_the_model(micro):
    from handoverkit.grasping.depth_quality import depth_quality

    rgb, depth, k = _gated_scene()
    empty = depth_quality(np.full_like(depth, 0.65), k, micro.config.thetas_deg)
    assert predict_grasps(micro, rgb, depth, k, quality=empty) == []
    other = depth_quality(depth, k, (0.0, 90.0))
    with pytest.raises(ConfigError, match="thetas"):
        predict_grasps(micro, rgb, depth, k, quality=other)
