"""Segments of a 2D laser scan and the per-segment features a leg classifier reads.

A leg seen by a shin-height scanner is a short convex arc (3-25 cm wide) standing out from what is
behind it; a wall piece is straight, a table leg thin, a bin's arc too flat. The features follow
Arras et al. ("Using boosted features for the detection of people in 2D range data", ICRA 2007) and
the leg_tracker project (Leigh et al., ICRA 2015), plus the depth jumps at both ends and the share
of beams that returned, which make them comparable across scanners of different resolution.
Everything is in the scanner frame, numpy only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import PerceptionError
from handoverkit.core.scan import LaserScan

FEATURE_NAMES = (
    "n_points", "chord_m", "lateral_width_m", "spread_m", "mad_m", "line_rms_m", "circle_radius_m",
    "circle_rms_m", "boundary_m", "boundary_std_m", "curvature_per_m", "mean_turn_rad", "bulge_m",
    "jump_first_m", "jump_last_m", "jump_min_m", "range_m", "fill", "convexity",
)
JUMP_CLIP_M = 1.0  # a neighbour with no return, or far behind, is a jump of this much
MAX_SEGMENT_M = 0.6  # longer segments are walls or furniture sides; their features are not needed


@dataclass(frozen=True, kw_only=True)
class SegmentConfig:
    gap_m: float = 0.08  # neighbouring returns farther apart start a new segment (grows with range, below)
    gap_beams: float = 2.5  # ... or farther apart than this many beam spacings at their range
    max_missing_beams: int = 2  # more consecutive beams without a return also split
    min_points: int = 3


@dataclass(frozen=True, kw_only=True)
class Segment:
    first: int  # beam indices (sorted beam order) of the first and last return
    last: int
    idx: NDArray[np.intp]  # beams of the segment's returns
    points_m: NDArray[np.float64]  # (n, 2) scanner frame

    @property
    def centroid_m(self) -> NDArray[np.float64]:
        return self.points_m.mean(axis=0)


def sorted_beams(scan: LaserScan) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Ranges (+inf for no return, NaN included) and angles in increasing angle order."""
    r = np.asarray(scan.ranges_m, dtype=float).ravel()
    a = np.asarray(scan.angles_rad, dtype=float).ravel()
    if r.size == 0 or r.shape != a.shape:
        raise PerceptionError(f"the laser scan needs as many ranges as angles, at least one; got {r.size} ranges "
                              f"and {a.size} angles")
    if not np.all(np.isfinite(a)):
        raise PerceptionError("the laser scan's beam angles must be finite")
    order = np.argsort(a, kind="stable")
    r = r[order]
    r = np.where(np.isfinite(r) & (r > 0), r, np.inf)
    return r, a[order]


def beam_step_rad(a: NDArray[np.float64]) -> float:
    return float(np.median(np.diff(a))) if len(a) > 1 else math.radians(0.5)


def segment_scan(r: NDArray[np.float64], a: NDArray[np.float64], config: SegmentConfig = SegmentConfig()) -> list[Segment]:
    """Split the returns, in beam order, where neighbours jump or beams are missing."""
    idx = np.nonzero(np.isfinite(r))[0]
    if len(idx) == 0:
        return []
    step = beam_step_rad(a)
    rr, aa = r[idx], a[idx]
    pts = np.stack([rr * np.cos(aa), rr * np.sin(aa)], axis=1)
    jump = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    gap = np.maximum(config.gap_m, config.gap_beams * step * np.minimum(rr[1:], rr[:-1]))
    breaks = np.nonzero((jump > gap) | (np.diff(idx) > config.max_missing_beams + 1))[0] + 1
    out = []
    for s in np.split(np.arange(len(idx)), breaks):
        if len(s) < config.min_points:
            continue
        p = pts[s]
        if float(np.linalg.norm(p[-1] - p[0])) > MAX_SEGMENT_M:
            continue
        out.append(Segment(first=int(idx[s[0]]), last=int(idx[s[-1]]), idx=idx[s], points_m=p))
    return out


def fit_circle(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], float, float]:
    """Least-squares (Kasa) circle: centre, radius, RMS residual; a straight run gives a huge radius."""
    mu = p.mean(axis=0)
    q = p - mu
    sv = np.linalg.svd(q, compute_uv=False)
    if len(sv) < 2 or sv[1] <= 1e-9 * max(float(sv[0]), 1e-12):
        return mu, math.inf, 0.0  # collinear: the least-squares system is singular, the circle infinite
    A = np.column_stack([q, np.ones(len(q))])
    sol = np.linalg.lstsq(A, -(q ** 2).sum(axis=1), rcond=None)[0]
    c = np.array([-sol[0] / 2, -sol[1] / 2])
    rad = math.sqrt(max(float(c @ c - sol[2]), 0.0))
    res = float(np.sqrt(np.mean((np.linalg.norm(q - c, axis=1) - rad) ** 2)))
    return c + mu, rad, res


def _jump(r: NDArray[np.float64], edge: int, out: int, edge_range: float) -> float:
    if out < 0 or out >= len(r) or not math.isfinite(r[out]):
        return JUMP_CLIP_M
    return float(np.clip(r[out] - edge_range, -JUMP_CLIP_M, JUMP_CLIP_M))


def segment_features(seg: Segment, r: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
    """The FEATURE_NAMES values of one segment (r, a: the whole scan, sorted)."""
    p = seg.points_m
    n = len(p)
    step = beam_step_rad(a)
    rs = r[seg.idx]
    mu = p.mean(axis=0)
    rng = float(np.linalg.norm(mu))
    chord_v = p[-1] - p[0]
    chord = float(np.linalg.norm(chord_v))
    span = float(a[seg.last] - a[seg.first]) + step
    lateral = span * float(rs.mean())
    d = p - mu
    spread = float(np.sqrt(np.mean((d ** 2).sum(axis=1))))
    mad = float(np.mean(np.linalg.norm(p - np.median(p, axis=0), axis=1)))
    sv = np.linalg.svd(d, compute_uv=False)
    line_rms = float(sv[-1] / math.sqrt(n)) if len(sv) > 1 else 0.0
    centre, radius, circ_rms = fit_circle(p)
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    # Menger curvature of consecutive triples: 4 * area / product of the sides.
    u, v, w = p[:-2], p[1:-1], p[2:]
    area2 = np.abs((v[:, 0] - u[:, 0]) * (w[:, 1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (w[:, 0] - u[:, 0]))
    sides = (np.linalg.norm(v - u, axis=1) * np.linalg.norm(w - v, axis=1) * np.linalg.norm(w - u, axis=1))
    curv = float(np.mean(2 * area2 / np.maximum(sides, 1e-12))) if n >= 3 else 0.0
    e1, e2 = v - u, w - v
    turn = np.arctan2(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0], (e1 * e2).sum(axis=1))
    normal = np.array([-chord_v[1], chord_v[0]]) / max(chord, 1e-9)
    normal = normal if normal @ p[0] < 0 else -normal  # towards the scanner
    inner = p[n // 4:n - n // 4] if n >= 4 else p
    bulge = float(np.mean((inner - p[0]) @ normal))
    j1 = _jump(r, seg.first, seg.first - 1, float(rs[0]))
    j2 = _jump(r, seg.last, seg.last + 1, float(rs[-1]))
    fill = n / (seg.last - seg.first + 1)
    # A leg's fitted centre lies behind its returns (seen from the scanner); a concave corner's in front.
    convexity = float(np.clip((np.linalg.norm(centre) - rng) / max(radius, 1e-3), -2.0, 2.0))
    return np.array([
        n, chord, lateral, spread, mad, line_rms, min(radius, 1.0), min(circ_rms, 0.1),
        float(steps.sum()), float(steps.std()), min(curv, 100.0), float(np.mean(np.abs(turn))) if len(turn) else 0.0,
        bulge, j1, j2, min(j1, j2), rng, fill, convexity,
    ], dtype=float)


def scan_segments_features(scan: LaserScan, config: SegmentConfig = SegmentConfig()
                           ) -> tuple[list[Segment], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Segments of a scan, their features (n_segments x len(FEATURE_NAMES)), and the sorted ranges and angles."""
    r, a = sorted_beams(scan)
    segs = segment_scan(r, a, config)
    X = np.array([segment_features(s, r, a) for s in segs]).reshape(len(segs), len(FEATURE_NAMES))
    return segs, X, r, a


__all__ = ["FEATURE_NAMES", "Segment", "SegmentConfig", "beam_step_rad", "fit_circle", "scan_segments_features",
           "segment_features", "segment_scan", "sorted_beams"]
