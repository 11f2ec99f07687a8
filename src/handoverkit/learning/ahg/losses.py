"""AHG-Net losses (seed 002 Sec. IV-B..E) and the per-taxonomy validation metrics.

Total = L_g over every point and head set + mean over graspable (point, taxonomy) pairs of
(L_d + L_p + L_a + L_j): L_g two-class cross entropy weighted [1, 10] (negative, positive); L_d
smooth L1 on the depth in centimetres; L_p smooth L1 between the quaternions, against the nearer of
q and -q (the same rotation); L_a = 1 - cos(angle between the two rotation matrices), computed as
2 (1 - (q . q_hat)^2), which equals (3 - trace(R^T R_hat)) / 2 for unit quaternions; L_j MSE on
the 20 joints. The seed sums over points; means keep the scale independent of batch and cloud size.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch.nn import functional as F

from handoverkit.learning.ahg.model import DEPTH_UNIT_M, AhgOutput

__all__ = ["GRASPABLE_WEIGHTS", "Targets", "ahg_loss", "angle_loss", "collapse_taxonomies", "grasp_metrics",
           "quat_angle_deg", "quat_position_loss"]

GRASPABLE_WEIGHTS = (1.0, 10.0)  # seed Sec. IV-E: graspable weight [1, 10]


@dataclass(frozen=True)
class Targets:
    graspable: torch.Tensor  # B x P x T long (0 / 1)
    depth_m: torch.Tensor  # B x P x T
    quat_wxyz: torch.Tensor  # B x P x T x 4
    joints_rad: torch.Tensor  # B x P x T x 20


def collapse_taxonomies(t: Targets) -> Targets:
    """Targets for the "w/o taxonomy" ablation: graspable if any taxonomy is, the regression targets of
    the first graspable taxonomy (T becomes 1)."""
    first = t.graspable.argmax(dim=-1, keepdim=True)  # first maximal index: the first graspable taxonomy

    def pick(x: torch.Tensor) -> torch.Tensor:
        if x.dim() == first.dim():
            return x.gather(-1, first)
        return x.gather(2, first[..., None].expand(*first.shape, x.shape[-1]))

    return Targets(graspable=t.graspable.amax(dim=-1, keepdim=True), depth_m=pick(t.depth_m),
                   quat_wxyz=pick(t.quat_wxyz), joints_rad=pick(t.joints_rad))


def quat_position_loss(q_hat: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
    """Per pair: smooth L1 summed over the 4 components, against the nearer of q and -q."""
    plus = F.smooth_l1_loss(q_hat, q, reduction="none").sum(-1)
    minus = F.smooth_l1_loss(q_hat, -q, reduction="none").sum(-1)
    return torch.minimum(plus, minus)


def angle_loss(q_hat: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
    """Per pair: 1 - cos(rotation angle between the two orientations), for unit quaternions."""
    dot = (F.normalize(q_hat, dim=-1) * F.normalize(q, dim=-1)).sum(-1)
    return 2.0 * (1.0 - dot * dot)


def quat_angle_deg(q_hat: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
    dot = (F.normalize(q_hat, dim=-1) * F.normalize(q, dim=-1)).sum(-1).abs().clamp(max=1.0)
    return torch.rad2deg(2.0 * torch.acos(dot))


def ahg_loss(out: AhgOutput, t: Targets) -> tuple[torch.Tensor, dict[str, float]]:
    """Total loss and its parts (floats) for one batch; targets already collapsed for the ablation."""
    weight = torch.tensor(GRASPABLE_WEIGHTS, dtype=out.logits.dtype)
    l_g = F.cross_entropy(out.logits.reshape(-1, 2), t.graspable.reshape(-1), weight=weight)
    pos = t.graspable == 1
    parts = {"graspable": float(l_g.detach())}
    if not bool(pos.any()):
        return l_g, {**parts, "depth": 0.0, "quat_pos": 0.0, "quat_angle": 0.0, "joints": 0.0, "total": parts["graspable"]}
    l_d = F.smooth_l1_loss(out.depth_m[pos] / DEPTH_UNIT_M, t.depth_m[pos] / DEPTH_UNIT_M)
    l_p = quat_position_loss(out.quat_wxyz[pos], t.quat_wxyz[pos]).mean()
    l_a = angle_loss(out.quat_wxyz[pos], t.quat_wxyz[pos]).mean()
    l_j = F.mse_loss(out.joints_rad[pos], t.joints_rad[pos])
    total = l_g + l_d + l_p + l_a + l_j
    parts.update(depth=float(l_d.detach()), quat_pos=float(l_p.detach()), quat_angle=float(l_a.detach()),
                 joints=float(l_j.detach()), total=float(total.detach()))
    return total, parts


def _topk_precision(score: np.ndarray, label: np.ndarray, k: int) -> float:
    """score, label: S x P. Mean over samples with a positive of the fraction of their top-k that are positive."""
    has = label.any(axis=1)
    if not has.any():
        return float("nan")
    top = np.argsort(-score[has], axis=1, kind="stable")[:, :k]
    return float(np.take_along_axis(label[has], top, axis=1).mean())


def _approach_angle_deg(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Angle between the z axes (the approach) of two M x 4 quaternion sets."""

    def z_axis(q: np.ndarray) -> np.ndarray:
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
        w, x, y, z = q.T
        return np.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], axis=-1)

    cos = (z_axis(qa) * z_axis(qb)).sum(-1).clip(-1.0, 1.0)
    return np.degrees(np.arccos(cos))


def _r(v: float) -> float | None:
    """Rounded for the JSON sidecar; None where undefined (no sample with a positive)."""
    return None if np.isnan(v) else round(v, 4)


def grasp_metrics(score: np.ndarray, pred: dict[str, np.ndarray], t: dict[str, np.ndarray],
                  names: tuple[str, ...]) -> dict[str, dict[str, float | None]]:
    """Per head set and over all: graspable accuracy / precision / recall at 0.5, top-1 and top-5
    precision (per sample with a positive; None if none has), depth MAE (mm), orientation error (deg), approach
    (tcp z) error (deg), joint RMSE (rad) on positives.
    score S x P x T, pred/t hold depth_m, quat_wxyz, joints_rad (t also graspable)."""
    g = t["graspable"].astype(bool)
    res: dict[str, dict[str, float | None]] = {}
    for k, name in enumerate(names):
        s, lab = score[..., k], g[..., k]
        hit = s >= 0.5
        m: dict[str, float] = {"positives": float(lab.mean()), "accuracy": float((hit == lab).mean()),
                               "precision": float((hit & lab).sum() / max(hit.sum(), 1)),
                               "recall": float((hit & lab).sum() / max(lab.sum(), 1)),
                               "top1_precision": _topk_precision(s, lab, 1), "top5_precision": _topk_precision(s, lab, 5)}
        if lab.any():
            m["depth_mae_mm"] = float(1000 * np.abs(pred["depth_m"][..., k][lab] - t["depth_m"][..., k][lab]).mean())
            ang = quat_angle_deg(torch.from_numpy(pred["quat_wxyz"][..., k, :][lab]),
                                 torch.from_numpy(t["quat_wxyz"][..., k, :][lab]))
            m["quat_err_deg_mean"], m["quat_err_deg_median"] = float(ang.mean()), float(ang.median())
            # the approach alone (tcp z axes): labels may differ from the prediction by a roll that
            # the object's symmetry makes equally good, which the full orientation error counts
            m["approach_err_deg_median"] = float(np.median(_approach_angle_deg(pred["quat_wxyz"][..., k, :][lab],
                                                                               t["quat_wxyz"][..., k, :][lab])))
            m["joints_rmse_rad"] = float(np.sqrt(((pred["joints_rad"][..., k, :][lab] -
                                                   t["joints_rad"][..., k, :][lab]) ** 2).mean()))
        res[name] = {key: _r(v) for key, v in m.items()}
    flat_s, flat_g = score.reshape(len(score), -1), g.reshape(len(g), -1)
    res["all"] = {"top1_precision": _r(_topk_precision(flat_s, flat_g, 1)),
                  "top5_precision": _r(_topk_precision(flat_s, flat_g, 5)),
                  "accuracy": _r(float(((score >= 0.5) == g).mean()))}
    return res
