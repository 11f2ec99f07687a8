"""The receiver's position from a 2D laser scan and the giver's frame built from it (the affordance
seed, 000, III-B).

The seed: "The receiver's 2D position is derived from the laser line scan data using a basic pass
through filter. Using the polar coordinates of the receiver, a giver's frame at the robot's base
rotated to face the receiver is computed. Both the handover location and orientation are defined
within this frame. The handover location is identified as the midpoint between the giver and receiver."

Both methods start with the seed's pass-through filter: keep beams with a return whose range and
angle lie in the configured windows (NaN counts as no return). Then:

- "nearest" (the seed's lab, nothing else in view; `estimate_receiver_nearest`): split the returns,
  in beam order, wherever neighbours are farther apart than `cluster_gap_m`, keep clusters of leg
  size, and take the mean of the centres of the nearest leg cluster and of the nearest other leg
  within `max_leg_separation_m` of it. A scanner sees a leg's near side, so that mean sits about
  0.8 of a leg radius short of the leg's axis; `leg_radius_m` pushes it back (0 = the plain mean).
- "robust" (a room; the default): segments are classified by lateral width, point count, the
  bulge of an arc towards the scanner (a wall piece is flat) and occluded edges; legs belonging to
  a rigid grid (three posts of equal width at the corners of a right angle: a table, a chair) are
  furniture; legs are paired into persons 0.1-0.5 m apart; a single leg counts as a person when
  something nearer could hide its partner. The receiver is the plausible person with the smallest
  range plus a `single_leg_penalty_m` for one-legged hypotheses, or, given `expected_region`, the
  one nearest that region. See docs/receiver_laser.md for the rule's limits.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.geometry import Pose, axis_angle_to_quat
from handoverkit.core.scan import LaserScan
from handoverkit.perception.leg_features import sorted_beams

METHODS = ("learned", "robust", "nearest")


@dataclass(frozen=True, kw_only=True)
class ReceiverFilterConfig:
    range_min_m: float = 0.2
    range_max_m: float = 2.5  # a receiver stands within arm's reach of the robot, not across the room
    angle_min_rad: float = -math.pi / 3  # +-60 deg in front of the scanner
    angle_max_rad: float = math.pi / 3
    cluster_gap_m: float = 0.05  # neighbouring returns farther apart than this start a new cluster
    min_cluster_points: int = 3
    max_leg_width_m: float = 0.25  # clusters wider than this are walls or furniture, not legs
    max_leg_separation_m: float = 0.5  # two legs of one person stand at most this far apart
    leg_radius_m: float = 0.0  # "nearest": move each leg centre this far away from the scanner (0 = off)
    method: str = "learned"  # one of METHODS
    # "learned" only (perception.legs): a leg classifier file (None: the shipped one) and its P(leg) cut
    leg_weights: str | None = None
    leg_threshold: float | None = None  # None: the file's (chosen on simulated validation scans)
    # "robust" only:
    min_leg_width_m: float = 0.07  # lateral extent of a leg seen whole; thinner is a chair or table leg
    min_occluded_leg_width_m: float = 0.025  # ... of a leg whose edge is hidden behind something nearer
    min_leg_separation_m: float = 0.1  # leg centres of one person at least this far apart
    min_leg_bulge_m: float = 0.008  # a leg's returns bulge towards the scanner; a flat wall piece does not
    max_post_width_m: float = 0.15  # segments up to this wide count as posts in the furniture-grid test
    single_leg_penalty_m: float = 0.4  # a one-leg person hypothesis ranks as if this much farther

    def __post_init__(self) -> None:
        if not 0.0 <= self.range_min_m < self.range_max_m:
            raise ConfigError(f"need 0 <= range_min_m < range_max_m, got {self.range_min_m}, {self.range_max_m}")
        if not self.angle_min_rad < self.angle_max_rad:
            raise ConfigError(f"need angle_min_rad < angle_max_rad, got {self.angle_min_rad}, {self.angle_max_rad}")
        for name in ("cluster_gap_m", "max_leg_width_m", "max_leg_separation_m", "min_leg_width_m",
                     "min_occluded_leg_width_m", "min_leg_separation_m", "max_post_width_m"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)}")
        if self.min_cluster_points < 1 or not 0.0 <= self.leg_radius_m <= 0.2:
            raise ConfigError("min_cluster_points must be >= 1 and leg_radius_m in [0, 0.2] m")
        if self.method not in METHODS:
            raise ConfigError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if not (self.min_leg_width_m <= self.max_leg_width_m and self.min_leg_separation_m < self.max_leg_separation_m):
            raise ConfigError("need min_leg_width_m <= max_leg_width_m and min_leg_separation_m < max_leg_separation_m")
        if self.leg_threshold is not None and not 0.0 < self.leg_threshold < 1.0:
            raise ConfigError(f"leg_threshold must be in (0, 1) or None, got {self.leg_threshold!r}")
        if not (self.min_leg_bulge_m >= 0 and 0 <= self.single_leg_penalty_m <= 5):
            raise ConfigError("min_leg_bulge_m must be >= 0 and single_leg_penalty_m in [0, 5] m")


@dataclass(frozen=True, kw_only=True)
class ReceiverRegion:
    """A hint where the receiver stands (world x, y), e.g. from a camera or the task."""

    center_m: tuple[float, float]
    radius_m: float = 0.5

    def __post_init__(self) -> None:
        c = np.asarray(self.center_m, dtype=float)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ConfigError(f"center_m must be two finite numbers (world x, y), got {self.center_m!r}")
        object.__setattr__(self, "center_m", (float(c[0]), float(c[1])))
        if not (math.isfinite(self.radius_m) and self.radius_m > 0):
            raise ConfigError(f"radius_m must be positive, got {self.radius_m!r}")


@dataclass(frozen=True, kw_only=True)
class ReceiverEstimate:
    position_m: NDArray[np.float64]  # (2,) receiver's x, y in the world
    range_m: float  # polar coordinates of the receiver in the scanner frame
    bearing_rad: float
    n_legs: int  # leg clusters used (1 or 2)
    n_points: int  # returns that passed the filter
    confidence: float = 1.0  # 0-1; "robust": lower for one leg, for rivals at a similar range, outside the hint
    n_persons: int = 1  # plausible person hypotheses in the window ("robust"; "nearest" reports 1)


def _clusters(points: NDArray, gap_m: float) -> list[NDArray[np.intp]]:
    if len(points) == 0:
        return []
    breaks = np.nonzero(np.linalg.norm(np.diff(points, axis=0), axis=1) > gap_m)[0] + 1
    return np.split(np.arange(len(points)), breaks)


def _window(r: NDArray, a: NDArray, c: ReceiverFilterConfig) -> NDArray[np.bool_]:
    return np.isfinite(r) & (r >= c.range_min_m) & (r <= c.range_max_m) & (a >= c.angle_min_rad) & (a <= c.angle_max_rad)


def _to_world(scan: LaserScan, p: NDArray) -> NDArray[np.float64]:
    T = scan.T_world_scanner
    return (T.rotation @ np.array([p[0], p[1], 0.0]) + np.asarray(T.position_m))[:2]


def _none_found(c: ReceiverFilterConfig, n: int, what: str) -> PerceptionError:
    return PerceptionError(f"no {what} in the laser scan within {c.range_min_m}-{c.range_max_m} m and "
                           f"{math.degrees(c.angle_min_rad):.0f} to {math.degrees(c.angle_max_rad):.0f} deg "
                           f"({n} returns passed the filter)")


def estimate_receiver_nearest(scan: LaserScan, config: ReceiverFilterConfig = ReceiverFilterConfig()) -> ReceiverEstimate:
    """The seed's rule: the nearest leg-sized cluster (and its nearest partner), whatever it is."""
    r, a = sorted_beams(scan)
    c = config
    keep = _window(r, a, c)
    r, a = r[keep], a[keep]
    pts = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    legs = []
    for idx in _clusters(pts, c.cluster_gap_m):
        p = pts[idx]
        if len(idx) >= c.min_cluster_points and np.linalg.norm(p[-1] - p[0]) <= c.max_leg_width_m:
            center = p.mean(axis=0)
            center = center + c.leg_radius_m * center / np.linalg.norm(center)
            legs.append(center)
    if not legs:
        raise _none_found(c, int(keep.sum()), "leg-sized cluster")
    legs = sorted(legs, key=lambda q: float(np.linalg.norm(q)))
    first = legs[0]
    partner = [q for q in legs[1:] if np.linalg.norm(q - first) <= c.max_leg_separation_m]
    used = [first] + partner[:1]
    center_scanner = np.mean(used, axis=0)
    return ReceiverEstimate(position_m=_to_world(scan, center_scanner), range_m=float(np.linalg.norm(center_scanner)),
                            bearing_rad=float(math.atan2(center_scanner[1], center_scanner[0])),
                            n_legs=len(used), n_points=int(keep.sum()))


@dataclass(frozen=True)
class _Segment:
    center: NDArray[np.float64]  # leg axis estimate, scanner frame
    range_m: float  # of the centre
    width_m: float  # lateral extent: angular span times range
    n: int
    occluded: bool  # an edge ends at something nearer: the segment may be cut short
    leg: bool  # passes the width, count and bulge tests
    mean: NDArray[np.float64]  # mean of its returns


@dataclass(frozen=True)
class _Line:
    """A long straight segment: a wall. Short pieces on its extension are the same wall, seen past an occluder."""

    point: NDArray[np.float64]
    direction: NDArray[np.float64]
    half_length_m: float

    def holds(self, q: NDArray[np.float64]) -> bool:
        d = q - self.point
        along = float(d @ self.direction)
        return abs(d[0] * self.direction[1] - d[1] * self.direction[0]) < 0.03 and abs(along) < self.half_length_m + 1.5


_MAX_LEG_RADIUS_M = 0.085  # fitted arc radius of a leg; bins and buckets are rounder than that
_OCCLUDER_MARGIN_M = 0.02  # a neighbouring beam this much nearer hides the segment's edge (one leg behind the other)


def _circle_radius_m(p: NDArray[np.float64]) -> float:
    """Radius of the least-squares (Kasa) circle through the points."""
    q = p - p.mean(axis=0)
    A = np.column_stack([q, np.ones(len(q))])
    D, E, F = np.linalg.lstsq(A, -(q ** 2).sum(axis=1), rcond=None)[0]
    return math.sqrt(max(D * D / 4 + E * E / 4 - F, 0.0))


def _segments(r: NDArray, a: NDArray, keep: NDArray, c: ReceiverFilterConfig) -> tuple[list[_Segment], list[_Line]]:
    idx = np.nonzero(keep)[0]
    if len(idx) == 0:
        return [], []
    step = float(np.median(np.diff(a))) if len(a) > 1 else math.radians(0.5)
    rr, aa = r[idx], a[idx]
    pts = np.stack([rr * np.cos(aa), rr * np.sin(aa)], axis=1)
    jump = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    # The gap between beams grows with range; one dropped beam inside a leg does not split it.
    gap = np.maximum(c.cluster_gap_m, 2.5 * step * np.minimum(rr[1:], rr[:-1]))
    breaks = np.nonzero((jump > gap) | (np.diff(idx) > 2))[0] + 1
    out, lines = [], []
    for s in np.split(np.arange(len(idx)), breaks):
        i0, i1 = int(idx[s[0]]), int(idx[s[-1]])
        rs, p = rr[s], pts[s]
        n = len(s)
        width = (float(aa[s[-1]] - aa[s[0]]) + step) * float(rs.mean())
        near = np.concatenate([r[max(i0 - 2, 0):i0], r[i1 + 1:i1 + 3]])
        side = np.concatenate([a[max(i0 - 2, 0):i0], a[i1 + 1:i1 + 3]])
        edge = min(rs[0], rs[-1])
        # Cut short by something nearer, or by the angle window (the object goes on outside it).
        cut = ((side < c.angle_min_rad) | (side > c.angle_max_rad)) & (np.abs(near - edge) < 0.1)
        occluded = bool(np.any(near < edge - _OCCLUDER_MARGIN_M) or np.any(cut))
        mid = rs[n // 3:n - n // 3] if n >= 3 else rs
        radius = float(np.clip(width / 2, 0.03, 0.09))
        bearing = float(aa[s].mean())
        depth = float(np.median(mid)) + radius
        center = depth * np.array([math.cos(bearing), math.sin(bearing)])
        leg = width <= c.max_leg_width_m and (
            (n >= c.min_cluster_points and width >= c.min_leg_width_m)
            or (occluded and n >= 2 and width >= c.min_occluded_leg_width_m))
        if leg and n >= 5:
            chord = p[-1] - p[0]
            normal = np.array([-chord[1], chord[0]]) / max(float(np.linalg.norm(chord)), 1e-9)
            normal = normal if normal @ p[0] < 0 else -normal  # towards the scanner
            inner = p[n // 4:n - n // 4] - p[0]
            # Half an arc (an occluded leg) bulges about a third as much as a whole one.
            leg = float(np.mean(inner @ normal)) >= c.min_leg_bulge_m * (0.5 if occluded else 1.0)
            leg = leg and (n < 6 or _circle_radius_m(p) <= _MAX_LEG_RADIUS_M)  # a bin's arc is flatter
        mean = p.mean(axis=0)
        if width > c.max_leg_width_m and n >= 8:
            _, sv, vt = np.linalg.svd(p - mean, full_matrices=False)
            if sv[1] / math.sqrt(n) < 0.02:
                lines.append(_Line(point=mean, direction=vt[0], half_length_m=float(sv[0] / math.sqrt(n) * math.sqrt(3))))
        out.append(_Segment(center=center, range_m=depth, width_m=width, n=n, occluded=occluded, leg=leg, mean=mean))
    return out, lines


def _in_grid(i: int, posts: NDArray, widths: NDArray, r: NDArray, a: NDArray) -> bool:
    """Post i and two others of about its width make a right angle with 0.3-1.8 m arms, and the
    rectangle's fourth corner is seen, or hidden behind one of the three: furniture (a table, a chair)."""
    same = np.abs(widths - widths[i]) <= 0.025  # rigid furniture has legs of one size
    same[i] = False
    q = posts[same]
    if len(q) < 2:
        return False
    pts = np.concatenate([posts[i:i + 1], q])
    d = pts[:, None, :] - pts[None, :, :]  # d[u, v] = pts[u] - pts[v]
    dist = np.linalg.norm(d, axis=2)
    ok = (dist >= 0.3) & (dist <= 1.8)
    for v in range(len(pts)):  # the right angle's vertex
        e = d[:, v, :] / np.maximum(dist[:, v:v + 1], 1e-9)
        good = ok[:, v][:, None] & ok[:, v][None, :] & (np.abs(e @ e.T) < 0.12)  # 90 +- 7 deg
        np.fill_diagonal(good, False)
        good[v, :] = False
        good[:, v] = False
        if v != 0:  # post i must be one of the three corners
            good[1:, :] = False
        for u, w in zip(*np.nonzero(good)):
            corner = pts[u] + pts[w] - pts[v]
            if np.min(np.linalg.norm(posts - corner, axis=1)) < 0.08:
                return True  # the fourth leg is there
            rho, beta = float(np.linalg.norm(corner)), math.atan2(corner[1], corner[0])
            b = int(np.clip(np.searchsorted(a, beta), 0, len(a) - 1))
            if not (a[0] <= beta <= a[-1] and math.isfinite(r[b]) and r[b] < rho - 0.1):
                continue
            hit = r[b] * np.array([math.cos(a[b]), math.sin(a[b])])
            if np.min(np.linalg.norm(pts[[u, v, w]] - hit, axis=1)) < 0.1:
                return True  # ... or hidden behind one of the other three (not behind a wall or a person)
    return False


def estimate_receiver_robust(scan: LaserScan, c: ReceiverFilterConfig,
                     region: ReceiverRegion | None) -> ReceiverEstimate:
    r, a = sorted_beams(scan)
    keep = _window(r, a, c)
    n_pts = int(keep.sum())
    segs, walls = _segments(r, a, keep, c)
    post_ids = [k for k, s in enumerate(segs) if s.width_m <= c.max_post_width_m]
    posts = np.array([segs[k].center for k in post_ids]).reshape(-1, 2)
    widths = np.array([segs[k].width_m for k in post_ids])
    legs = [k for k, s in enumerate(segs) if s.leg and not any(w.holds(s.mean) for w in walls)
            and not (s.width_m <= c.max_post_width_m and _in_grid(post_ids.index(k), posts, widths, r, a))]
    # Person hypotheses: (rank key, centre, legs used, confidence, plausible).
    hyps: list[tuple[float, NDArray[np.float64], tuple[int, ...], float, bool]] = []
    paired: set[int] = set()
    for x, i in enumerate(legs):
        for j in legs[x + 1:]:
            sep = float(np.linalg.norm(segs[i].center - segs[j].center))
            if c.min_leg_separation_m <= sep <= c.max_leg_separation_m:
                mid = (segs[i].center + segs[j].center) / 2
                hyps.append((float(np.linalg.norm(mid)), mid, (i, j), 0.9, True))
                paired.update((i, j))
    step = float(np.median(np.diff(a))) if len(a) > 1 else math.radians(0.5)
    for i in legs:
        if i in paired:
            continue
        s = segs[i]
        bearing = math.atan2(s.center[1], s.center[0])
        half = math.atan2(c.max_leg_separation_m, s.range_m)
        around = np.abs(a - bearing) <= half
        # The partner may hide behind something nearer, or behind this leg (then the cluster is wide).
        hidden = s.occluded or s.width_m >= 0.15 or bool(np.any(r[around] < s.range_m - 0.15 - step))
        hyps.append((s.range_m + c.single_leg_penalty_m, s.center, (i,), 0.6 if hidden else 0.25, hidden))
    if not hyps:
        raise _none_found(c, n_pts, "person (a leg pair, or a leg whose partner may be hidden)")
    plausible = [h for h in hyps if h[4]] or hyps
    world = [_to_world(scan, h[1]) for h in plausible]
    factor = 1.0
    if region is not None:
        d = [float(np.linalg.norm(w - np.asarray(region.center_m))) for w in world]
        inside = [k for k in range(len(plausible)) if d[k] <= region.radius_m]
        if inside:
            best = min(inside, key=lambda k: d[k])
        else:
            best, factor = min(range(len(plausible)), key=lambda k: plausible[k][0]), 0.5
    else:
        best = min(range(len(plausible)), key=lambda k: plausible[k][0])
    key, center, used, conf, _ = plausible[best]
    # Another person at a similar range: a laser alone cannot say which one is the receiver.
    rivals = [h for k, h in enumerate(plausible) if k != best and not set(h[2]) & set(used)
              and float(np.linalg.norm(world[k] - world[best])) > c.max_leg_separation_m and h[0] < key + 0.5]
    if rivals and region is None:
        factor *= 0.5
    persons = {h[2] for h in plausible if not any(set(h[2]) < set(g[2]) for g in plausible)}
    return ReceiverEstimate(position_m=world[best], range_m=float(np.linalg.norm(center)),
                            bearing_rad=float(math.atan2(center[1], center[0])), n_legs=len(used), n_points=n_pts,
                            confidence=conf * factor, n_persons=len(persons))


@dataclass(frozen=True, kw_only=True)
class GiverFrame:
    """The giver's frame: at the robot's base, z up, x rotated (about z) to point at the receiver."""

    T_world_giver: Pose
    receiver_position_m: NDArray[np.float64]  # (2,) world x, y
    distance_m: float  # horizontal base-to-receiver distance

    def handover_location_m(self, height_m: float) -> NDArray[np.float64]:
        """The midpoint between giver and receiver (seed 000), at world height `height_m`."""
        base = np.asarray(self.T_world_giver.position_m)
        mid = (base[:2] + self.receiver_position_m) / 2
        return np.array([mid[0], mid[1], height_m])


def giver_frame(receiver_position_m: NDArray, T_world_base: Pose) -> GiverFrame:
    """The giver's frame at the robot base `T_world_base` (its position; z stays world-up), yawed by
    the receiver's bearing from the base."""
    rec = np.asarray(receiver_position_m, dtype=float)[:2]
    base = np.asarray(T_world_base.position_m)
    d = rec - base[:2]
    dist = float(np.linalg.norm(d))
    if dist < 1e-3:
        raise PerceptionError("the receiver stands on the robot base; the giver's frame has no direction")
    q = axis_angle_to_quat([0.0, 0.0, 1.0], math.atan2(d[1], d[0]))
    return GiverFrame(T_world_giver=Pose(position_m=tuple(base), quat_wxyz=tuple(q)), receiver_position_m=rec,
                      distance_m=dist)


__all__ = ["METHODS", "GiverFrame", "ReceiverEstimate", "ReceiverFilterConfig", "ReceiverRegion",
           "estimate_receiver_nearest", "estimate_receiver_robust", "giver_frame"]
