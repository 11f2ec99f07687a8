"""The receiver from learned leg detections: in one scan (`estimate_receiver_learned`, the "learned"
method of perception.receiver_laser) and over a stream of scans (`ReceiverTracker`, which tracks
every person and keeps to the chosen one while it lives).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import PerceptionError
from handoverkit.core.scan import LaserScan
from handoverkit.perception.leg_features import sorted_beams
from handoverkit.perception.leg_model import LegClassifier, default_classifier
from handoverkit.perception.legs import Leg, LegDetectorConfig, Person, detect_legs, in_window, pair_legs, rank_key
from handoverkit.perception.person_tracker import Detection, PersonTracker, Track, TrackerConfig
from handoverkit.perception.receiver_laser import (
    ReceiverEstimate,
    ReceiverFilterConfig,
    ReceiverRegion,
    _to_world,
    _window,
)

STICKY_M = 0.5  # the receiver chosen last scan keeps its place against a person up to this much nearer
NEW_TRACK_PENALTY_M = 0.3  # a person first seen in this scan ranks as if this much farther


@lru_cache(maxsize=4)
def _classifier(path: str | None) -> LegClassifier:
    return default_classifier() if path is None else LegClassifier.load(path)


def _detector(c: ReceiverFilterConfig) -> LegDetectorConfig:
    return LegDetectorConfig(threshold=c.leg_threshold, max_pair_m=c.max_leg_separation_m)


def _window_of(c: ReceiverFilterConfig, margin_m: float = 0.0):
    def inside(p: NDArray[np.float64]) -> bool:
        return in_window(p, c.range_min_m - margin_m, c.range_max_m + margin_m, c.angle_min_rad, c.angle_max_rad)
    return inside


def people_in_scan(scan: LaserScan, c: ReceiverFilterConfig) -> tuple[list[Leg], list[Person]]:
    legs = detect_legs(scan, _detector(c), _classifier(c.leg_weights))
    return legs, pair_legs(legs, _detector(c))


def _estimate(scan: LaserScan, p_scanner: NDArray[np.float64], n_legs: int, n_points: int, conf: float,
              n_persons: int) -> ReceiverEstimate:
    return ReceiverEstimate(position_m=_to_world(scan, p_scanner), range_m=float(np.linalg.norm(p_scanner)),
                            bearing_rad=math.atan2(float(p_scanner[1]), float(p_scanner[0])), n_legs=n_legs,
                            n_points=n_points, confidence=conf, n_persons=n_persons)


def _n_window(scan: LaserScan, c: ReceiverFilterConfig) -> int:
    r, a = sorted_beams(scan)
    return int(_window(r, a, c).sum())


def _no_person(c: ReceiverFilterConfig, n: int, n_legs: int) -> PerceptionError:
    return PerceptionError(f"no person (leg pair or single leg) in the laser scan within {c.range_min_m}-"
                           f"{c.range_max_m} m and {math.degrees(c.angle_min_rad):.0f} to "
                           f"{math.degrees(c.angle_max_rad):.0f} deg ({n} returns passed the filter, "
                           f"{n_legs} legs found in the whole scan)")


def _pick(people: list, key, scan: LaserScan, region: ReceiverRegion | None):
    if region is None:
        return min(people, key=key), 1.0
    d = [float(np.linalg.norm(_to_world(scan, _pos(p)) - np.asarray(region.center_m))) for p in people]
    inside = [k for k in range(len(people)) if d[k] <= region.radius_m]
    if inside:
        return people[min(inside, key=lambda k: d[k])], 1.0
    return min(people, key=key), 0.5


def _pos(p: Person | Track) -> NDArray[np.float64]:
    return p.center_m if isinstance(p, Person) else p.position_m


def estimate_receiver_learned(scan: LaserScan, c: ReceiverFilterConfig,
                              region: ReceiverRegion | None = None) -> ReceiverEstimate:
    """One scan: the nearest person in the window (one-legged people count single_leg_penalty_m farther)."""
    legs, people = people_in_scan(scan, c)
    inside = _window_of(c)
    cands = [p for p in people if inside(p.center_m)]
    if not cands:
        raise _no_person(c, _n_window(scan, c), len(legs))
    key = lambda p: rank_key(p, c.single_leg_penalty_m)  # noqa: E731
    best, factor = _pick(cands, key, scan, region)
    # Another person at a similar range: a laser alone cannot say which one is the receiver.
    rivals = [p for p in cands if p is not best and key(p) < key(best) + 0.5
              and float(np.linalg.norm(p.center_m - best.center_m)) > c.max_leg_separation_m]
    if rivals and factor == 1.0 and region is None or rivals and factor < 1.0:  # the hint did not decide
        factor *= 0.5
    conf = best.score * (1.0 if len(best.legs) == 2 else 0.6) * factor
    return _estimate(scan, best.center_m, len(best.legs), _n_window(scan, c), conf, len(cands))


@dataclass(frozen=True, kw_only=True)
class TrackedEstimate:
    """One scan's result from ReceiverTracker: an estimate, or None with the reason."""

    estimate: ReceiverEstimate | None
    reason: str = ""  # why there is no estimate
    predicted: bool = False  # the receiver was not seen in this scan: its track's prediction
    track_id: int = -1
    legs: tuple[Leg, ...] = ()  # every leg found in the scan
    people: tuple[Person, ...] = ()


class ReceiverTracker:
    """Feed scans in time order; each `update` gives the receiver's estimate for that scan."""

    def __init__(self, config: ReceiverFilterConfig | None = None, tracker: TrackerConfig | None = None,
                 region: ReceiverRegion | None = None) -> None:
        self.config, self.region = config or ReceiverFilterConfig(), region
        self.tracker = PersonTracker(tracker or TrackerConfig())
        self._chosen: int | None = None

    def update(self, scan: LaserScan) -> TrackedEstimate:
        c = self.config
        legs, people = people_in_scan(scan, c)
        near = _window_of(c, margin_m=0.5)  # tracks continue a little outside the window
        dets = [Detection(position_m=p.center_m, n_legs=len(p.legs), score=p.score) for p in people if near(p.center_m)]
        tracks = self.tracker.update(dets, scan.timestamp_s)
        inside = _window_of(c)
        cands = [t for t in tracks if inside(t.position_m)]
        if not cands:
            self._chosen = None
            why = (f"no person in the window ({len(legs)} legs in the scan)" if legs
                   else "no leg in the scan")
            return TrackedEstimate(estimate=None, reason=why, legs=tuple(legs), people=tuple(people))

        def key(t: Track) -> float:
            k = t.range_m + (c.single_leg_penalty_m if t.n_legs == 1 else 0.0)
            k += NEW_TRACK_PENALTY_M if t.hits == 1 else 0.0
            return k - (STICKY_M if t.id == self._chosen else 0.0)

        best, factor = _pick(cands, key, scan, self.region)
        self._chosen = best.id
        conf = best.score * (1.0 if best.n_legs == 2 else 0.6) * factor * (0.5 if best.misses else 1.0)
        est = _estimate(scan, best.position_m, best.n_legs, _n_window(scan, c), conf, len(cands))
        return TrackedEstimate(estimate=est, predicted=best.misses > 0, track_id=best.id, legs=tuple(legs),
                               people=tuple(people))


__all__ = ["ReceiverTracker", "TrackedEstimate", "estimate_receiver_learned", "people_in_scan"]
