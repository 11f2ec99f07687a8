import torch

from handoverkit.learning.ahg.pointnet2 import (
    FeaturePropagation,
    SetAbstraction,
    ball_query,
    farthest_point_sample,
    gather_points,
)


def test_farthest_point_sample_spreads_and_is_deterministic():
    # two tight clusters far apart: the first two samples must come from different clusters
    a = torch.randn(50, 3) * 0.001
    xyz = torch.cat([a, a + torch.tensor([1.0, 0, 0])])[None].repeat(2, 1, 1)
    idx = farthest_point_sample(xyz, 8)
    assert idx.shape == (2, 8) and torch.equal(idx[0], idx[1])
    assert idx[0, 0] == 0 and idx[0, 1] >= 50
    assert len(set(idx[0].tolist())) == 8


def test_ball_query_stays_within_radius_and_pads_with_first():
    xyz = torch.tensor([[[0.0, 0, 0], [0.01, 0, 0], [0.5, 0, 0], [0.02, 0, 0]]])
    centres = xyz[:, :1]
    idx = ball_query(0.015, 4, xyz, centres)
    assert idx.tolist() == [[[0, 1, 0, 0]]]  # members 0 and 1, padded with the first
    d = (gather_points(xyz, idx) - centres[:, :, None]).norm(dim=-1)
    assert (d <= 0.015).all()


def test_set_abstraction_and_propagation_shapes_and_interpolation():
    xyz = torch.rand(3, 256, 3) * 0.1
    feats = torch.randn(3, 6, 256)
    sa = SetAbstraction(64, 0.03, 16, 6, (16, 32))
    centres, f = sa(xyz, feats)
    assert centres.shape == (3, 64, 3) and f.shape == (3, 32, 64)
    top_c, top_f = SetAbstraction(None, 0.1, 0, 32, (40,))(centres, f)
    assert top_c.shape == (3, 1, 3) and top_f.shape == (3, 40, 1)
    fp = FeaturePropagation(32 + 6, (24,))
    assert fp(xyz, centres, feats, f).shape == (3, 24, 256)
    # interpolating at the sparse points themselves gives back their features (inverse distance ~ 1/0)
    fp_id = FeaturePropagation(32, (32,))
    fp_id.mlp = torch.nn.Identity()
    assert torch.allclose(fp_id(centres, centres, None, f), f, rtol=1e-2, atol=1e-2)
    # a point midway between two sparse points (the third far away) takes about their mean
    sparse = torch.tensor([[[0.0, 0, 0], [0.02, 0, 0], [1.0, 0, 0]]])
    vals = torch.tensor([[[1.0, 3.0, 100.0]]])
    mid = fp_id(torch.tensor([[[0.01, 0, 0]]]), sparse, None, vals)
    assert abs(float(mid) - 2.0) < 0.05
