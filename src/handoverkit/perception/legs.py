"""Legs in a 2D laser scan by a learned classifier, legs paired into people, and the receiver among them
(the "learned" method of perception.receiver_laser, its default).

Segments (leg_features) get P(leg) from the shipped gradient-boosted trees (leg_model, trained on
simulated scans only). Legs 5-50 cm apart pair into a person at their midpoint; a leg left over is a
one-legged person (its partner hidden, or missed). The receiver is the person in the window with the
smallest range, a one-legged person counting `single_leg_penalty_m` farther, as in the "robust" rule.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.scan import LaserScan
from handoverkit.perception.leg_features import SegmentConfig, beam_step_rad, scan_segments_features
from handoverkit.perception.leg_model import LegClassifier, default_classifier

AXIS_OFFSET = 0.64  # the centroid of a half circle lies 2/pi of the radius in front of its axis


@dataclass(frozen=True, kw_only=True)
class Leg:
    center_m: NDArray[np.float64]  # (2,) leg axis estimate, scanner frame
    probability: float
    n_points: int
    width_m: float  # lateral extent
    first_beam: int  # sorted beam indices of its first and last return
    last_beam: int


@dataclass(frozen=True, kw_only=True)
class Person:
    center_m: NDArray[np.float64]  # (2,) scanner frame: midpoint of the legs
    legs: tuple[int, ...]  # indices into the detected legs
    score: float  # mean P(leg) of its legs

    @property
    def range_m(self) -> float:
        return float(np.linalg.norm(self.center_m))


@dataclass(frozen=True, kw_only=True)
class LegDetectorConfig:
    segment: SegmentConfig = SegmentConfig()
    threshold: float | None = None  # P(leg) above which a segment is a leg; None: the weights file's
    max_leg_width_m: float = 0.35
    min_pair_m: float = 0.05  # leg centres of one person: at least ...
    max_pair_m: float = 0.5  # ... and at most this far apart


def detect_legs(scan: LaserScan, config: LegDetectorConfig = LegDetectorConfig(),
                classifier: LegClassifier | None = None) -> list[Leg]:
    """Every segment the classifier takes for a leg, in beam order."""
    clf = classifier or default_classifier()
    segs, X, r, a = scan_segments_features(scan, config.segment)
    if not segs:
        return []
    p = clf.proba(X)
    thr = clf.threshold if config.threshold is None else config.threshold
    step = beam_step_rad(a)
    out = []
    for s, prob in zip(segs, p):
        width = float(a[s.last] - a[s.first] + step) * float(np.mean(r[s.idx]))
        if prob < thr or width > config.max_leg_width_m:
            continue
        c = s.centroid_m
        radius = float(np.clip(width / 2, 0.03, 0.08))
        c = c + AXIS_OFFSET * radius * c / max(float(np.linalg.norm(c)), 1e-9)
        out.append(Leg(center_m=c, probability=float(prob), n_points=len(s.idx), width_m=width,
                       first_beam=s.first, last_beam=s.last))
    return out


def pair_legs(legs: list[Leg], config: LegDetectorConfig = LegDetectorConfig()) -> list[Person]:
    """Greedy pairing, closest pairs first; each leg in at most one person, leftovers alone."""
    pairs = []
    for i in range(len(legs)):
        for j in range(i + 1, len(legs)):
            d = float(np.linalg.norm(legs[i].center_m - legs[j].center_m))
            if config.min_pair_m <= d <= config.max_pair_m:
                pairs.append((d, i, j))
    used: set[int] = set()
    people = []
    for _, i, j in sorted(pairs):
        if i in used or j in used:
            continue
        used.update((i, j))
        people.append(Person(center_m=(legs[i].center_m + legs[j].center_m) / 2, legs=(i, j),
                             score=(legs[i].probability + legs[j].probability) / 2))
    for i, leg in enumerate(legs):
        if i not in used:
            people.append(Person(center_m=leg.center_m, legs=(i,), score=leg.probability))
    return people


def in_window(p: NDArray[np.float64], range_min_m: float, range_max_m: float, angle_min_rad: float,
              angle_max_rad: float) -> bool:
    rho, beta = float(np.linalg.norm(p)), math.atan2(float(p[1]), float(p[0]))
    return range_min_m <= rho <= range_max_m and angle_min_rad <= beta <= angle_max_rad


def rank_key(person: Person, single_leg_penalty_m: float) -> float:
    """Smaller is more likely the receiver: range, one-legged people as if farther."""
    return person.range_m + (single_leg_penalty_m if len(person.legs) == 1 else 0.0)


__all__ = ["Leg", "LegDetectorConfig", "Person", "detect_legs", "in_window", "pair_legs", "rank_key"]
