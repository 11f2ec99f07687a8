import numpy as np
import pytest
import torch

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import quat_to_matrix
from handoverkit.learning.ahg.losses import angle_loss, collapse_taxonomies, quat_position_loss
from handoverkit.learning.ahg.model import AhgConfig, build_ahg, load_ahg, save_ahg
from handoverkit.learning.ahg.train import batch_tensors, evaluate, train_steps


def _cloud(b=2, p=256):
    pts = torch.rand(b, p, 3) * 0.1
    return pts, torch.nn.functional.normalize(torch.randn(b, p, 3), dim=-1)


@pytest.mark.parametrize("per_taxonomy, t", [(True, 5), (False, 1)])
def test_output_shapes(per_taxonomy, t):
    model = build_ahg(AhgConfig(per_taxonomy=per_taxonomy)).eval()
    out = model(*_cloud())
    assert out.logits.shape == (2, 256, t, 2) and out.depth_m.shape == (2, 256, t)
    assert out.quat_wxyz.shape == (2, 256, t, 4) and out.joints_rad.shape == (2, 256, t, 20)
    assert torch.allclose(out.quat_wxyz.norm(dim=-1), torch.ones(2, 256, t), atol=1e-5)
    assert ((out.score() >= 0) & (out.score() <= 1)).all()
    assert model.config.output_names == (model.config.taxonomies if per_taxonomy else ("any",))


def test_full_is_the_bigger_net_and_translation_does_not_matter():
    small, full = build_ahg(), build_ahg(AhgConfig(size="full"))
    n_small = sum(p.numel() for p in small.parameters())
    assert sum(p.numel() for p in full.parameters()) > 5 * n_small and n_small < 700_000  # < 3 MB as float32
    small.eval()
    pts, nrm = _cloud(1)
    with torch.no_grad():  # clouds are centred: the camera or object frame offset is irrelevant
        assert torch.allclose(small(pts, nrm).logits, small(pts + torch.tensor([0.3, -1.0, 2.0]), nrm).logits, atol=1e-4)


def test_bad_config_and_weights(tmp_path):
    with pytest.raises(ConfigError, match="accepted: small, full"):
        AhgConfig(size="huge")
    with pytest.raises(ConfigError, match="one is missing"):
        load_ahg(tmp_path / "none.pt")
    path = save_ahg(tmp_path / "a.pt", build_ahg(AhgConfig(per_taxonomy=False)))
    path.with_suffix(".pt.json").write_text('{"format": "handoverkit-ahg-weights/1", "config": {"size": "full"}}')
    with pytest.raises(ConfigError, match="does not hold AHG-Net weights"):
        load_ahg(path)


def test_save_load_round_trip(tmp_path):
    model = build_ahg().eval()
    back = load_ahg(save_ahg(tmp_path / "w.pt", model, note="x"))
    pts, nrm = _cloud(1)
    with torch.no_grad():
        assert torch.equal(model(pts, nrm).joints_rad, back(pts, nrm).joints_rad)


def test_quaternion_losses_are_sign_invariant_and_match_rotation_matrices():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(20, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    r = rng.normal(size=(20, 4))
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    la = angle_loss(torch.tensor(r), torch.tensor(q)).numpy()
    # the seed's L_a: 1 - cos of the angle between the two rotation matrices
    cos = np.array([(np.trace(quat_to_matrix(a).T @ quat_to_matrix(b)) - 1) / 2 for a, b in zip(q, r)])
    assert np.allclose(la, 1 - cos, atol=1e-9)
    assert torch.allclose(quat_position_loss(torch.tensor(r), torch.tensor(q)),
                          quat_position_loss(torch.tensor(r), -torch.tensor(q)))
    assert float(angle_loss(torch.tensor(q), -torch.tensor(q)).abs().max()) < 1e-9


def test_ablation_targets_take_the_first_graspable_taxonomy(mixed_sample):
    _, _, t = batch_tensors(mixed_sample, np.array([0]), AhgConfig())
    c = collapse_taxonomies(t)
    assert c.graspable.shape == (1, 256, 1) and c.joints_rad.shape == (1, 256, 1, 20)
    g = t.graspable[0]
    i = int(torch.nonzero(g.any(-1))[0, 0])
    first = int(torch.nonzero(g[i])[0, 0])
    assert c.graspable[0, i, 0] == 1 and torch.equal(c.joints_rad[0, i, 0], t.joints_rad[0, i, first])


def test_overfits_one_sample(mixed_sample):
    model = build_ahg()
    hist = train_steps(model, mixed_sample, steps=60, batch_size=1, lr=5e-3, seed=0, shuffle_points=False)
    first, last = hist[0], hist[-1]
    assert last["total"] < 0.1 * first["total"]
    for part in ("graspable", "depth", "quat_angle", "joints"):
        assert last[part] < 0.2 * first[part], part
    metrics = evaluate(model, mixed_sample)
    labelled = [name for name in model.config.taxonomies if metrics[name]["positives"] > 0]
    assert len(labelled) >= 2
    for name in model.config.taxonomies:
        assert metrics[name]["accuracy"] > 0.9, (name, metrics[name])
    for name in labelled:
        assert metrics[name]["top1_precision"] == 1.0
        assert metrics[name]["quat_err_deg_mean"] < 15 and metrics[name]["depth_mae_mm"] < 3


def test_normal_frame_orientation_head_starts_from_the_approach():
    from handoverkit.learning.ahg.model import approach_frame_quat

    with pytest.raises(ConfigError, match="accepted: cloud, normal"):
        AhgConfig(quat_frame="world")
    n = torch.nn.functional.normalize(torch.randn(500, 3), dim=-1)
    n[0], n[1] = torch.tensor([0.0, 0, 1]), torch.tensor([0.0, 0, -1])  # the singular and the identity case
    w, x, y, z = approach_frame_quat(n).unbind(-1)
    z_axis = torch.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], -1)
    assert torch.allclose(z_axis, -n, atol=1e-5)
    # a head that outputs the identity predicts exactly the approach against the normal
    model = build_ahg(AhgConfig(quat_frame="normal")).eval()
    last = model.pose[-1]
    torch.nn.init.zeros_(last.weight)
    torch.nn.init.zeros_(last.bias)
    with torch.no_grad():
        last.bias[1::5] = 1.0  # channel t * 5 + 1: the w of taxonomy t's quaternion
        pts, nrm = _cloud(1)
        q = model(pts, nrm).quat_wxyz[0]
    w, x, y, z = q.unbind(-1)
    z_axis = torch.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], -1)
    assert torch.allclose(z_axis, -nrm[0][:, None, :].expand_as(z_axis), atol=1e-5)


def test_noise_jitters_the_points_only_and_keeps_their_order(mixed_sample):
    """The seed's "w. noise": the input points move by about sigma; targets and normals do not."""
    idx = np.array([0])
    clean, nrm0, t0 = batch_tensors(mixed_sample, idx, AhgConfig())
    noisy, nrm1, t1 = batch_tensors(mixed_sample, idx, AhgConfig(), np.random.default_rng(0), noise_m=0.002, shuffle=False)
    d = (noisy - clean).numpy()
    assert 0.0015 < d.std() < 0.0025 and np.abs(d.mean()) < 0.0005
    assert torch.equal(nrm0, nrm1) and torch.equal(t0.graspable, t1.graspable) and torch.equal(t0.joints_rad, t1.joints_rad)
    model = build_ahg(AhgConfig())
    assert len(train_steps(model, mixed_sample, steps=2, batch_size=1, noise_m=0.002)) == 2
