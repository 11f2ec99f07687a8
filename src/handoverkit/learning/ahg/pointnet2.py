"""PointNet++ building blocks in plain PyTorch (no compiled CUDA ops, so they run on any CPU):
farthest point sampling, ball query grouping, set abstraction and feature propagation by inverse
distance weighted 3-nearest-neighbour interpolation.

Tensors are batch-first: xyz B x N x 3, features B x C x N (channels first, as Conv1d wants).
"""
from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

__all__ = ["FeaturePropagation", "SetAbstraction", "ball_query", "farthest_point_sample", "gather_points", "mlp1d",
           "square_distance"]


def square_distance(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """B x N x M squared distances between a (B x N x 3) and b (B x M x 3)."""
    d = (a * a).sum(-1, keepdim=True) - 2 * a @ b.transpose(1, 2) + (b * b).sum(-1)[:, None, :]
    return d.clamp_min(0.0)  # rounding can make the expansion slightly negative


def gather_points(points: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """points B x N x C gathered by idx B x S (or B x S x K) into B x S (x K) x C."""
    b = points.shape[0]
    batch = torch.arange(b, device=points.device).view(b, *([1] * (idx.dim() - 1)))
    return points[batch, idx]


def farthest_point_sample(xyz: torch.Tensor, npoint: int, start: torch.Tensor | None = None) -> torch.Tensor:
    """B x npoint indices of iteratively farthest points. Starts from point 0 (or `start`, B) so that
    inference is deterministic; shuffle the input in training for variety."""
    b, n, _ = xyz.shape
    idx = torch.zeros(b, npoint, dtype=torch.long, device=xyz.device)
    dist = torch.full((b, n), float("inf"), device=xyz.device)
    far = torch.zeros(b, dtype=torch.long, device=xyz.device) if start is None else start
    batch = torch.arange(b, device=xyz.device)
    for i in range(npoint):
        idx[:, i] = far
        d = ((xyz - xyz[batch, far][:, None, :]) ** 2).sum(-1)
        dist = torch.minimum(dist, d)
        far = dist.argmax(-1)
    return idx


def ball_query(radius: float, nsample: int, xyz: torch.Tensor, centres: torch.Tensor) -> torch.Tensor:
    """B x S x nsample indices of up to nsample points of xyz within `radius` of each centre (B x S x 3),
    the first ones by index; a ball with fewer repeats its first member (the centre itself is always in
    it when the centres were sampled from xyz)."""
    n = xyz.shape[1]
    d2 = square_distance(centres, xyz)
    order = torch.arange(n, device=xyz.device).expand_as(d2)
    cand = torch.where(d2 <= radius * radius, order, torch.full_like(order, n))
    k = min(nsample, n)
    group = cand.topk(k, dim=-1, largest=False).values  # the k smallest indices inside the ball, sorted
    first = group[..., :1].expand_as(group)
    group = torch.where(group == n, first, group)
    # A centre farther than radius from every point (only if centres are not input points) takes point 0.
    group = torch.where(group == n, torch.zeros_like(group), group)
    if k < nsample:
        group = torch.cat([group, group[..., :1].expand(*group.shape[:-1], nsample - k)], dim=-1)
    return group


def _groups(width: int) -> int:
    # GroupNorm, not PointNet++'s BatchNorm: statistics per cloud, so training on a batch of one (or a
    # few) clouds and inference on one behave the same (BatchNorm's running statistics did not).
    return 8 if width % 8 == 0 else 1


def _mlp2d(c_in: int, widths: Sequence[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for w in widths:
        layers += [nn.Conv2d(c_in, w, 1, bias=False), nn.GroupNorm(_groups(w), w), nn.ReLU(inplace=True)]
        c_in = w
    return nn.Sequential(*layers)


def mlp1d(c_in: int, widths: Sequence[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for w in widths:
        layers += [nn.Conv1d(c_in, w, 1, bias=False), nn.GroupNorm(_groups(w), w), nn.ReLU(inplace=True)]
        c_in = w
    return nn.Sequential(*layers)


class SetAbstraction(nn.Module):
    """Sample `npoint` centres by FPS, group up to `nsample` neighbours within `radius` (relative
    coordinates and their features), shared MLP, max-pool. npoint None groups all points into one."""

    def __init__(self, npoint: int | None, radius: float, nsample: int, c_in: int, widths: Sequence[int]) -> None:
        super().__init__()
        self.npoint, self.radius, self.nsample = npoint, radius, nsample
        self.mlp = _mlp2d(c_in + 3, widths)
        self.out_channels = widths[-1]

    def forward(self, xyz: torch.Tensor, feats: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
        """xyz B x N x 3, feats B x C x N (or None) -> centres B x S x 3, features B x C' x S."""
        if self.npoint is None:
            centres = xyz.mean(dim=1, keepdim=True)
            grouped = ((xyz - centres) / self.radius)[:, None]  # B x S=1 x K=N x 3
            if feats is not None:
                grouped = torch.cat([grouped, feats.transpose(1, 2)[:, None]], dim=-1)
        else:
            centres = gather_points(xyz, farthest_point_sample(xyz, self.npoint))
            idx = ball_query(self.radius, self.nsample, xyz, centres)
            # Relative coordinates scaled by the radius: each level sees its neighbourhood at unit size.
            grouped = (gather_points(xyz, idx) - centres[:, :, None, :]) / self.radius
            if feats is not None:
                grouped = torch.cat([grouped, gather_points(feats.transpose(1, 2), idx)], dim=-1)
        out = self.mlp(grouped.permute(0, 3, 2, 1))  # B x C x K x S
        return centres, out.max(dim=2).values


class FeaturePropagation(nn.Module):
    """Carry features from sparse points (xyz2, feats2) back to dense points (xyz1) by inverse
    distance weighting of the 3 nearest, concatenate the dense level's skip features, shared MLP."""

    def __init__(self, c_in: int, widths: Sequence[int]) -> None:
        super().__init__()
        self.mlp = mlp1d(c_in, widths)
        self.out_channels = widths[-1]

    def forward(self, xyz1: torch.Tensor, xyz2: torch.Tensor, feats1: torch.Tensor | None,
                feats2: torch.Tensor) -> torch.Tensor:
        n, s = xyz1.shape[1], xyz2.shape[1]
        if s == 1:
            interp = feats2.expand(-1, -1, n)
        else:
            k = min(3, s)
            d2, idx = square_distance(xyz1, xyz2).topk(k, dim=-1, largest=False)
            w = 1.0 / (d2 + 1e-8)
            w = w / w.sum(-1, keepdim=True)
            near = gather_points(feats2.transpose(1, 2), idx)  # B x N x k x C
            interp = (near * w[..., None]).sum(2).transpose(1, 2)
        x = interp if feats1 is None else torch.cat([feats1, interp], dim=1)
        return self.mlp(x)
