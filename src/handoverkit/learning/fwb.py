"""The weighted F-measure F^w_beta (Margolin, Zelnik-Manor and Tal, "How to evaluate foreground
maps?", CVPR 2014), the score of the UMD part-affordance benchmark and of AffNet-DR.

For one binary ground truth G and a foreground map D in [0, 1] (here a binary affordance mask):
the error E = |G - D|; inside G an error is replaced by the Gaussian-smoothed (7 x 7, sigma 5,
zero padding) error field when that is smaller, where the field outside G carries the error of
the nearest G pixel (errors that neighbour each other count less than scattered ones); outside G
errors weigh 2 - exp(ln(0.5) / 5 * distance to G) (false alarms far from the object count more).
Then TP^w = |G| - sum of weighted errors in G, FP^w = the weighted errors outside G,
R^w = 1 - mean weighted error in G, P^w = TP^w / (TP^w + FP^w), and
F^w_beta = (1 + beta^2) P^w R^w / (beta^2 P^w + R^w), beta^2 = 1.

Per affordance the benchmark scores every image whose ground truth holds that affordance and
averages; an image without it is skipped (F^w is undefined for an empty G). An empty prediction
scores 0 (the zero padding of the reference filter would otherwise leave a little recall at the
image border).
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.core.errors import ConfigError

_EPS = np.finfo(np.float64).eps


def _gaussian_kernel(size: int = 7, sigma: float = 5.0) -> NDArray[np.float64]:
    ax = np.arange(size) - (size - 1) / 2
    g = np.exp(-(ax[:, None] ** 2 + ax[None, :] ** 2) / (2 * sigma ** 2))
    return g / g.sum()


_KERNEL = _gaussian_kernel()


def weighted_fmeasure(pred: NDArray, gt: NDArray, beta2: float = 1.0) -> float:
    """F^w_beta of foreground map `pred` (bool, or float in [0, 1]) against binary `gt` (H x W);
    NaN when `gt` is empty."""
    g = np.asarray(gt).astype(bool)
    d = np.asarray(pred, dtype=np.float64)
    if d.shape != g.shape or g.ndim != 2:
        raise ConfigError(f"pred and gt must be H x W arrays of one shape, got {d.shape} and {g.shape}")
    if d.size and (d.min() < 0 or d.max() > 1):
        raise ConfigError("pred must be a foreground map in [0, 1] (a mask or probabilities)")
    if not g.any():
        return float("nan")
    if not d.any():
        return 0.0
    E = np.abs(d - g)
    dist, idx = ndimage.distance_transform_edt(~g, return_indices=True)
    Et = E.copy()
    bg = ~g
    Et[bg] = E[idx[0][bg], idx[1][bg]]  # outside G: the error of the nearest G pixel
    EA = ndimage.correlate(Et, _KERNEL, mode="constant", cval=0.0)
    min_e = E.copy()
    closer = g & (EA < E)
    min_e[closer] = EA[closer]
    B = np.ones_like(E)
    B[bg] = 2.0 - np.exp(np.log(0.5) / 5.0 * dist[bg])
    Ew = min_e * B
    tp = g.sum() - Ew[g].sum()
    fp = Ew[bg].sum()
    recall = 1.0 - Ew[g].mean()
    precision = tp / (_EPS + tp + fp)
    return float((1 + beta2) * recall * precision / (_EPS + recall + beta2 * precision))


class FwbAccumulator:
    """Per-affordance F^w over many label maps (UMD ids), averaged over the images holding each."""

    def __init__(self, classes: Sequence[str] = UMD_AFFORDANCES) -> None:
        self.classes = tuple(classes)
        self.scores: dict[int, list[float]] = {c: [] for c in range(1, len(self.classes))}

    def add(self, pred_labels: NDArray, gt_labels: NDArray) -> None:
        p, g = np.asarray(pred_labels), np.asarray(gt_labels)
        if p.shape != g.shape:
            raise ConfigError(f"prediction {p.shape} and ground truth {g.shape} differ in shape")
        for c in np.unique(g):
            if c > 0 and c in self.scores:
                self.scores[int(c)].append(weighted_fmeasure(p == c, g == c))

    def result(self) -> dict[str, float]:
        """{affordance: mean F^w (NaN if never in the ground truth)} plus "mean" over the present ones
        and "images" per affordance under "<name>_images"."""
        out: dict[str, float] = {}
        for c, v in self.scores.items():
            out[self.classes[c]] = float(np.mean(v)) if v else float("nan")
            out[f"{self.classes[c]}_images"] = float(len(v))
        present = [out[self.classes[c]] for c, v in self.scores.items() if v]
        out["mean"] = float(np.mean(present)) if present else float("nan")
        return out


def fwb_per_affordance(preds: Iterable[NDArray], gts: Iterable[NDArray]) -> dict[str, float]:
    """`FwbAccumulator` over pairs of label maps."""
    acc = FwbAccumulator()
    for p, g in zip(preds, gts, strict=True):
        acc.add(p, g)
    return acc.result()


__all__ = ["FwbAccumulator", "fwb_per_affordance", "weighted_fmeasure"]
