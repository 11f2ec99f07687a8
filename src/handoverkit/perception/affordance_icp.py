"""Object pose by affordance-aware ICP (the affordance seed, 000, III-B): "the object's pose is
determined based on a modified ICP algorithm that computes the nearest neighbour only within same
affordances ... once the ICP algorithm converges, object rotation is computed using singular
value decomposition", from a source cloud chosen by the affordances seen.

Here: observed points (any frame: camera or world) with a UMD affordance id each are matched to a
`LabelledCloud` (object frame) by nearest neighbours searched only among source points of the same
id (one cKDTree per id); each iteration keeps the nearest `trim_fraction` of every id's pairs
(a trimmed ICP: outliers and the part of the model the camera cannot see do not pull), weights the
ids so that a small handle counts against a big head, and solves the rigid transform by SVD
(Kabsch). Ids seen but absent from the source are ignored, as are source ids not seen.

ICP is local, so it starts from many guesses and keeps the best by a cost that adds label
agreement (does an observed point's nearest model point, of any id, carry its id?) to the
trimmed RMS distance: the handle-to-utility axis of the per-affordance centroids, spun about
itself; the principal axes; and, with `up_m` (the vertical in the observed frame), yaws about
the vertical, upright and flipped. Each guess runs `coarse_iterations`; the `keep_best` lowest
costs are refined to convergence.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from handoverkit.core.affordance import NUM_AFFORDANCE_CLASSES
from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, quat_to_matrix
from handoverkit.perception.affordance_models import (
    GENERIC_UTILITY_LABEL,
    OBSERVATION_COMBINATIONS,
    LabelledCloud,
)

Method = Literal["rule", "observation"]
_UTILITY_ORDER = (2, 3, 5, 6, 4)  # cut, scoop, pound, support, contain: the generic tool's utility part takes the first seen


@dataclass(frozen=True, kw_only=True)
class AffordanceICPConfig:
    max_points: int = 600  # observed points used (a seeded random subset of larger clouds)
    min_points: int = 30  # fewer usable labelled points: PerceptionError
    min_label_points: int = 8  # an id with fewer observed points does not shape the initial guesses
    coarse_iterations: int = 10
    max_iterations: int = 50
    keep_best: int = 3  # guesses refined to convergence
    trim_fraction: float = 0.85  # of each id's pairs, the nearest kept per iteration
    inlier_m: float = 0.01  # a pair nearer than this is an inlier (and the cost's distance scale)
    tolerance_m: float = 1e-5  # converged when no point moves more than this between iterations
    up_m: tuple[float, float, float] | None = None  # the vertical in the observed frame: yaw and flip restarts
    n_yaw: int = 8  # restarts about the vertical (each upright and flipped)
    n_spin: int = 6  # restarts about the handle-to-utility axis
    restarts: bool = True  # False: only `initial` (or the first guess) is refined
    label_weight: float = 1.0  # cost per unit of label disagreement
    up_prior_weight: float = 0.1  # with up_m: cost per unit of (1 - cos) between the model's +z and up
    seed: int = 0

    def __post_init__(self) -> None:
        if self.min_points < 4 or self.max_points < self.min_points:
            raise ConfigError(f"need 4 <= min_points <= max_points, got {self.min_points}, {self.max_points}")
        if not 0.3 <= self.trim_fraction <= 1.0:
            raise ConfigError(f"trim_fraction must be in [0.3, 1], got {self.trim_fraction}")
        if self.inlier_m <= 0 or self.tolerance_m <= 0 or self.max_iterations < 1 or self.coarse_iterations < 1:
            raise ConfigError("inlier_m and tolerance_m must be positive, the iteration counts at least 1")
        if self.keep_best < 1 or self.n_yaw < 0 or self.n_spin < 0:
            raise ConfigError("keep_best must be >= 1, n_yaw and n_spin >= 0")
        if self.up_m is not None and (len(self.up_m) != 3 or not np.linalg.norm(self.up_m) > 0):
            raise ConfigError(f"up_m must be a non-zero 3-vector or None, got {self.up_m}")


@dataclass(frozen=True, kw_only=True)
class PoseEstimate:
    T_frame_object: Pose  # the source's object frame in the frame the observed points are given in
    rmse_m: float  # RMS distance of the kept (trimmed) same-affordance pairs
    inlier_fraction: float  # observed points used within inlier_m of a same-affordance model point
    label_agreement: float  # observed points whose nearest model point (any id) carries their id
    n_iterations: int  # of the kept solution, coarse and refining together
    restarts: int  # initial guesses tried
    n_points: int  # observed points used
    cost: float  # what chose this solution among the guesses


def present_labels(labels: NDArray, min_count: int = 30) -> set[int]:
    """Affordance ids (1..7) with at least `min_count` points or pixels: what the segmenter saw."""
    ids, counts = np.unique(np.asarray(labels).ravel(), return_counts=True)
    return {int(i) for i, c in zip(ids, counts) if 1 <= i < NUM_AFFORDANCE_CLASSES and c >= min_count}


def select_source(labels_present: Iterable[int], method: Method, sources: Mapping[str, LabelledCloud]) -> LabelledCloud:
    """The source cloud for the affordances seen. "rule": a wrap-grasp, or a contain without a
    grasp, is a container (the generic cup); anything else the generic tool, its utility part
    relabelled with the first utility seen (cut, scoop, pound, support, contain). "observation":
    the combination of `OBSERVATION_COMBINATIONS` with the largest Jaccard overlap (ties: first listed)."""
    seen = {int(v) for v in labels_present if 1 <= int(v) < NUM_AFFORDANCE_CLASSES}
    if not seen:
        raise PerceptionError("no affordance (ids 1-7) seen: no source cloud to match")
    try:
        if method == "rule":
            if 7 in seen or (4 in seen and 1 not in seen):
                return sources["rule:container"]
            utility = next((u for u in _UTILITY_ORDER if u in seen), GENERIC_UTILITY_LABEL)
            return sources["rule:grasp"].relabelled(GENERIC_UTILITY_LABEL, utility)
        if method == "observation":
            scores = [len(seen & ids) / len(seen | ids) for _, ids, _ in OBSERVATION_COMBINATIONS]
            name = OBSERVATION_COMBINATIONS[int(np.argmax(scores))][0]
            return sources[f"observation:{name}"]
    except KeyError as exc:
        raise ConfigError(f"the source clouds lack {exc}; pass load_affordance_models()") from None
    raise ConfigError(f"unknown orientation method {method!r}; accepted: rule, observation")


def _rotation_between(a: NDArray, b: NDArray) -> NDArray[np.float64]:
    """The smallest rotation taking direction a onto direction b."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(a @ b)
    if s < 1e-9:
        if c > 0:
            return np.eye(3)
        perp = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
        return quat_to_matrix(axis_angle_to_quat(perp, math.pi))
    return quat_to_matrix(axis_angle_to_quat(axis, math.atan2(s, c)))


def _about(axis: NDArray, angle: float) -> NDArray[np.float64]:
    return quat_to_matrix(axis_angle_to_quat(axis, angle))


def kabsch(src: NDArray, dst: NDArray, weights: NDArray | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """R, t minimising the weighted sum of |R src_i + t - dst_i|^2 (SVD, reflection excluded)."""
    w = np.ones(len(src)) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    cs, cd = w @ src, w @ dst
    H = (src - cs).T @ ((dst - cd) * w[:, None])
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return R, cd - R @ cs


class _Problem:
    """The observed points grouped by id, the source's trees, and one guess's ICP."""

    def __init__(self, points: NDArray, labels: NDArray, source: LabelledCloud, config: AffordanceICPConfig) -> None:
        self.c = config
        self.ids = [int(i) for i in np.unique(labels)]
        self.groups = {i: points[labels == i] for i in self.ids}
        self.src = {i: source.points_m[source.labels == i] for i in self.ids}
        self.trees = {i: cKDTree(self.src[i]) for i in self.ids}
        self.all_tree, self.all_labels = cKDTree(source.points_m), source.labels
        self.points, self.labels = points, labels
        # Each id's pairs weigh sqrt(n) in all: a 40-point handle still turns a 500-point head.
        self.weight = {i: 1.0 / math.sqrt(len(self.groups[i])) for i in self.ids}

    def pairs(self, R: NDArray, t: NDArray, trim: bool = True) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """Observed points, their same-id model points (object frame), distances, weights."""
        obs, mod, dist, wts = [], [], [], []
        for i in self.ids:
            p = self.groups[i]
            d, k = self.trees[i].query((p - t) @ R)
            if trim and len(d) > 4:
                keep = d <= np.quantile(d, self.c.trim_fraction)
                p, d, k = p[keep], d[keep], k[keep]
            obs.append(p)
            mod.append(self.src[i][k])
            dist.append(d)
            wts.append(np.full(len(d), self.weight[i]))
        return np.concatenate(obs), np.concatenate(mod), np.concatenate(dist), np.concatenate(wts)

    def run(self, R: NDArray, t: NDArray, iterations: int) -> tuple[NDArray, NDArray, int]:
        for n in range(1, iterations + 1):
            obs, mod, _, w = self.pairs(R, t)
            R_new, t_new = kabsch(mod, obs, w)
            moved = np.abs(mod @ (R_new - R).T + (t_new - t)).max()
            R, t = R_new, t_new
            if moved < self.c.tolerance_m:
                return R, t, n
        return R, t, iterations

    def cost(self, R: NDArray, t: NDArray) -> tuple[float, float, float, float]:
        """(cost, trimmed rmse, inlier fraction, label agreement) of a solution."""
        _, _, d_trim, _ = self.pairs(R, t)
        _, _, d_all, _ = self.pairs(R, t, trim=False)
        rmse = float(np.sqrt(np.mean(d_trim ** 2)))
        inliers = float(np.mean(d_all < self.c.inlier_m))
        _, k = self.all_tree.query((self.points - t) @ R)
        agreement = float(np.mean(self.all_labels[k] == self.labels))
        cost = rmse / self.c.inlier_m + (1.0 - inliers) + self.c.label_weight * (1.0 - agreement)
        if self.c.up_m is not None:
            up = np.asarray(self.c.up_m, dtype=float)
            cost += self.c.up_prior_weight * (1.0 - float(R[:, 2] @ up) / float(np.linalg.norm(up)))
        return cost, rmse, inliers, agreement


def _guesses(pb: _Problem, source: LabelledCloud, config: AffordanceICPConfig) -> list[NDArray[np.float64]]:
    """Initial rotations (object to frame)."""
    out: list[NDArray[np.float64]] = []
    big = [i for i in pb.ids if len(pb.groups[i]) >= config.min_label_points]
    if len(big) >= 2:  # the handle-to-utility axis: grasp (or the largest id) to the other ids' centroid
        anchor = 1 if 1 in big else max(big, key=lambda i: len(pb.groups[i]))
        others = [i for i in big if i != anchor]
        a_obs = np.mean([pb.groups[i].mean(axis=0) for i in others], axis=0) - pb.groups[anchor].mean(axis=0)
        a_src = np.mean([pb.src[i].mean(axis=0) for i in others], axis=0) - pb.src[anchor].mean(axis=0)
        if np.linalg.norm(a_obs) > 1e-3 and np.linalg.norm(a_src) > 1e-3:
            R0 = _rotation_between(a_src, a_obs)
            out += [_about(a_obs, 2 * math.pi * k / max(config.n_spin, 1)) @ R0 for k in range(max(config.n_spin, 1))]
    if config.up_m is not None:
        up = np.asarray(config.up_m, dtype=float)
        R_up = _rotation_between(np.array([0.0, 0, 1]), up)
        flip = _about(np.array([1.0, 0, 0]), math.pi)
        for k in range(config.n_yaw):
            yaw = _about(up, 2 * math.pi * k / config.n_yaw) @ R_up
            out += [yaw, yaw @ flip]
    # Principal axes, matched by size, every proper sign choice.
    _, V_obs = np.linalg.eigh(np.cov(pb.points.T))
    _, V_src = np.linalg.eigh(np.cov(source.points_m.T))
    for s in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        S = np.diag([s[0], s[1], s[0] * s[1] * np.linalg.det(V_obs) * np.linalg.det(V_src)])
        out.append(V_obs @ S @ V_src.T)
    return out


def affordance_icp(observed_points_m: NDArray, observed_labels: NDArray, source: LabelledCloud, *,
                   initial: Pose | None = None, config: AffordanceICPConfig = AffordanceICPConfig()) -> PoseEstimate:
    """The pose of `source`'s object frame in the observed points' frame (see the module docstring)."""
    P = np.asarray(observed_points_m, dtype=float)
    L = np.asarray(observed_labels)
    if P.ndim != 2 or P.shape[1] != 3 or L.shape != (len(P),):
        raise ConfigError(f"need N x 3 points and N labels, got shapes {P.shape} and {L.shape}")
    usable = np.isfinite(P).all(axis=1) & np.isin(L, list(source.label_set))
    n_usable = int(usable.sum())
    if n_usable < config.min_points:
        raise PerceptionError(f"affordance ICP needs at least {config.min_points} labelled points with an affordance of "
                              f"the source {source.name!r} ({sorted(source.label_set)}); got {n_usable} of {len(P)}")
    P, L = P[usable], L[usable].astype(np.uint8)
    if len(P) > config.max_points:
        keep = np.random.default_rng(config.seed).choice(len(P), config.max_points, replace=False)
        P, L = P[keep], L[keep]
    pb = _Problem(P, L, source, config)

    def placed(R: NDArray) -> tuple[NDArray, NDArray]:  # centroids of the shared ids, matched
        t = np.mean([pb.groups[i].mean(axis=0) - R @ pb.src[i].mean(axis=0) for i in pb.ids], axis=0)
        return R, t

    starts = [(initial.rotation, np.asarray(initial.position_m, dtype=float))] if initial is not None else []
    if config.restarts or not starts:
        starts += [placed(R) for R in _guesses(pb, source, config)]
    if not config.restarts:
        starts = starts[:1]
    coarse = []
    for R, t in starts:
        R, t, n = pb.run(R, t, config.coarse_iterations)
        coarse.append((pb.cost(R, t)[0], R, t, n))
    coarse.sort(key=lambda c: c[0])
    best: tuple[tuple[float, float, float, float], NDArray, NDArray, int] | None = None
    for _, R, t, n in coarse[:config.keep_best]:
        R, t, m = pb.run(R, t, config.max_iterations)
        scored = pb.cost(R, t)
        if best is None or scored[0] < best[0][0]:
            best = (scored, R, t, n + m)
    assert best is not None  # starts is never empty
    (cost, rmse, inliers, agreement), R, t, n_it = best
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return PoseEstimate(T_frame_object=Pose.from_matrix(T), rmse_m=rmse, inlier_fraction=inliers,
                        label_agreement=agreement, n_iterations=n_it, restarts=len(starts), n_points=len(P), cost=cost)


__all__ = ["AffordanceICPConfig", "PoseEstimate", "affordance_icp", "kabsch", "present_labels", "select_source"]
