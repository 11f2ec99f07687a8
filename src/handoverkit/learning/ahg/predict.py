"""AHG-Net inference on any object cloud: resampled to the net's 256 points (farthest point sampling
down, repetition up), normals estimated when not given, and per point and taxonomy the graspable
score, approach depth, hand orientation and 20 joints, plus candidates sorted by score (seed 002
Sec. V-C: the predicted graspable value is the confidence). Imports torch, never handoverkit.sim.

A candidate's tcp position is `point - depth_m * normal` (docs/dexterous_net.md), its orientation
the tcp frame's (z = approach, x along the fingers), both in the cloud's frame.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from numpy.typing import ArrayLike, NDArray

from handoverkit.core.errors import ConfigError, ObservationError, TooFewPointsError
from handoverkit.learning.ahg.dataset import NUM_POINTS
from handoverkit.learning.ahg.model import AhgNet, load_ahg
from handoverkit.learning.ahg.synthetic import farthest_point_indices

__all__ = ["MIN_POINTS", "SHIPPED_WEIGHTS", "WEIGHTS_DIR", "AhgPrediction", "DexGraspCandidate", "estimate_normals",
           "load_model", "predict_grasps", "resample_indices"]

WEIGHTS_DIR = Path(__file__).with_name("weights")
# made by scripts/train_ahg.py: ahg-small on synthetic rule-made labels, ahg-sim (--preset sim) on the
# simulator's hold-tested grasps (docs/dexterous_net.md)
# ahg-small-noise (--preset noise): ahg-small's data with the points jittered 2 mm, the seed's "w. noise";
# ahg-sim200 (--preset sim200): the seed-sized simulated data set, 200 objects and 5,000 scenes
SHIPPED_WEIGHTS = {"ahg-small": "ahg-small.pt", "ahg-sim": "ahg-sim.pt", "ahg-small-noise": "ahg-small-noise.pt",
                   "ahg-sim200": "ahg-sim200.pt"}
MIN_POINTS = 16  # fewer cannot fill the first set abstraction's neighbourhoods or fit a normal
NORMAL_NEIGHBOURS = 12
FPS_MAX_INPUT = 4096  # larger clouds are strided down to this before farthest point sampling


def load_model(ref: str | Path = "ahg-small") -> AhgNet:
    """A shipped name (ahg-small, ahg-sim) or a path to a .pt with its .pt.json sidecar."""
    name = str(ref)
    path = WEIGHTS_DIR / SHIPPED_WEIGHTS[name] if name in SHIPPED_WEIGHTS else Path(name)
    if not path.is_file():
        raise ConfigError(f"AHG-Net weights {name!r} not found; accepted: {', '.join(SHIPPED_WEIGHTS)} or a .pt path")
    return load_ahg(path)


@dataclass(frozen=True, kw_only=True)
class DexGraspCandidate:
    point_index: int  # into the caller's points
    taxonomy: str
    score: float  # graspable probability
    depth_m: float
    position_m: NDArray[np.float64]  # tcp position, cloud frame
    quat_wxyz: NDArray[np.float64]  # tcp orientation, cloud frame, w >= 0
    joints_rad: NDArray[np.float64]  # 20, in the hand model's order


@dataclass(frozen=True, kw_only=True)
class AhgPrediction:
    """Per net point (256) and taxonomy; `source_index` maps net points to the caller's points."""

    taxonomies: tuple[str, ...]
    points_m: NDArray[np.float64]  # 256 x 3
    normals: NDArray[np.float64]  # 256 x 3, unit (given or estimated)
    source_index: NDArray[np.int64]  # 256
    score: NDArray[np.float64]  # 256 x T
    depth_m: NDArray[np.float64]  # 256 x T
    quat_wxyz: NDArray[np.float64]  # 256 x T x 4
    joints_rad: NDArray[np.float64]  # 256 x T x 20
    candidates: tuple[DexGraspCandidate, ...]  # best first, one per (caller point, taxonomy)


def _as_cloud(name: str, a: ArrayLike) -> NDArray[np.float64]:
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise ObservationError(f"{name} must be an N x 3 array of numbers") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ObservationError(f"{name} must be N x 3, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ObservationError(f"{name} holds non-finite values (NaN or inf); drop those points first")
    return arr


def resample_indices(n: int, k: int = NUM_POINTS, points: NDArray[np.float64] | None = None) -> NDArray[np.int64]:
    """k indices into n points: farthest point sampling when n > k (points needed; over an evenly
    strided 4096 of them when n is larger), else every point once and then repeated in order (the
    net's pooling is unaffected by duplicates)."""
    if n > k:
        if points is None:
            raise ConfigError("resampling down needs the points")
        if n <= FPS_MAX_INPUT:
            return farthest_point_indices(points, k)
        # FPS costs n per sample; an evenly strided subset first keeps a 20k-point cloud at ~4k's cost
        stride = np.linspace(0, n - 1, FPS_MAX_INPUT).astype(np.int64)
        return stride[farthest_point_indices(points[stride], k)]
    return np.arange(k) % n


def estimate_normals(points: NDArray[np.float64], support: NDArray[np.float64] | None = None,
                     viewpoint_m: ArrayLike | None = None) -> NDArray[np.float64]:
    """Unit normals of `points` by PCA of their nearest neighbours in `support` (default the points),
    turned towards `viewpoint_m` (e.g. the camera origin) or, without one, away from the centroid."""
    support = points if support is None else support
    k = min(NORMAL_NEIGHBOURS, len(support))
    d2 = ((points[:, None, :] - support[None, :, :]) ** 2).sum(-1)
    near = support[np.argpartition(d2, k - 1, axis=1)[:, :k]]
    centred = near - near.mean(axis=1, keepdims=True)
    _, vecs = np.linalg.eigh(centred.transpose(0, 2, 1) @ centred)
    normals = vecs[:, :, 0]  # the smallest eigenvalue's vector
    ref = (np.asarray(viewpoint_m, dtype=np.float64) - points) if viewpoint_m is not None else points - points.mean(0)
    flip = (normals * ref).sum(1) < 0
    normals[flip] *= -1
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def predict_grasps(model: AhgNet, points: ArrayLike, normals: ArrayLike | None = None, *,
                   viewpoint_m: ArrayLike | None = None, max_candidates: int = 100,
                   min_score: float = 0.0) -> AhgPrediction:
    """Grasp predictions for an object cloud (N x 3, metres; N >= 16) with optional unit normals."""
    pts = _as_cloud("points", points)
    if len(pts) < MIN_POINTS:
        raise TooFewPointsError(f"AHG-Net needs at least {MIN_POINTS} object points, got {len(pts)}")
    nrm_all = None if normals is None else _as_cloud("normals", normals)
    if nrm_all is not None:
        if nrm_all.shape != pts.shape:
            raise ObservationError(f"normals must match points ({pts.shape}), got {nrm_all.shape}")
        lengths = np.linalg.norm(nrm_all, axis=1)
        if (lengths < 1e-6).any():
            raise ObservationError("normals hold zero-length vectors; pass normals=None to estimate them")
        nrm_all = nrm_all / lengths[:, None]
    if max_candidates < 0:
        raise ConfigError(f"max_candidates must be >= 0, got {max_candidates}")
    idx = resample_indices(len(pts), NUM_POINTS, pts)
    sel = pts[idx]
    if nrm_all is not None:
        nrm = nrm_all[idx]
    else:
        support = pts if len(pts) <= 2048 else pts[np.linspace(0, len(pts) - 1, 2048).astype(int)]
        nrm = estimate_normals(sel, support, viewpoint_m)
    model.eval()
    with torch.inference_mode():
        out = model(torch.from_numpy(sel[None].astype(np.float32)), torch.from_numpy(nrm[None].astype(np.float32)))
    score = out.score()[0].double().numpy()
    depth = out.depth_m[0].double().numpy()
    quat = out.quat_wxyz[0].double().numpy()
    quat = np.where(quat[..., :1] < 0, -quat, quat)
    joints = out.joints_rad[0].double().numpy()
    names = model.config.output_names
    cands: list[DexGraspCandidate] = []
    seen: set[tuple[int, int]] = set()
    for flat in np.argsort(-score, axis=None, kind="stable"):
        if len(cands) >= max_candidates:
            break
        i, t = divmod(int(flat), score.shape[1])
        if score[i, t] < min_score:
            break
        key = (int(idx[i]), t)
        if key in seen:  # an upsampled cloud repeats points
            continue
        seen.add(key)
        cands.append(DexGraspCandidate(point_index=key[0], taxonomy=names[t], score=float(score[i, t]),
                                       depth_m=float(depth[i, t]), position_m=sel[i] - depth[i, t] * nrm[i],
                                       quat_wxyz=quat[i, t], joints_rad=joints[i, t]))
    return AhgPrediction(taxonomies=names, points_m=sel, normals=nrm, source_index=idx.astype(np.int64), score=score,
                         depth_m=depth, quat_wxyz=quat, joints_rad=joints, candidates=tuple(cands))
