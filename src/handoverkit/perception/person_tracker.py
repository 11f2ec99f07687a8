"""People tracked across laser scans: constant velocity, nearest-neighbour association with a gate.

A track survives `max_misses` scans without a detection on its prediction, so a leg pair missed
in one scan (occluded, or split into pieces) keeps its estimate; a gap in time longer than
`max_dt_s` (a bag made of several recordings) starts over. Positions are 2D, in the scanner frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError


@dataclass(frozen=True, kw_only=True)
class TrackerConfig:
    gate_m: float = 0.5  # a detection this far from a track's prediction may continue it
    max_speed_mps: float = 2.5  # faster velocity estimates are clipped (walking is 1-1.5 m/s)
    max_misses: int = 2  # scans a track coasts on its prediction without a detection
    max_dt_s: float = 1.0  # a longer gap between scans restarts the tracker
    position_gain: float = 0.8  # weight of the detection against the prediction
    velocity_gain: float = 0.5  # weight of the newest velocity against the previous estimate

    def __post_init__(self) -> None:
        if not (self.gate_m > 0 and self.max_speed_mps > 0 and self.max_dt_s > 0 and self.max_misses >= 0):
            raise ConfigError("gate_m, max_speed_mps and max_dt_s must be positive and max_misses >= 0")
        if not (0 < self.position_gain <= 1 and 0 <= self.velocity_gain <= 1):
            raise ConfigError("position_gain must be in (0, 1] and velocity_gain in [0, 1]")


@dataclass(kw_only=True)
class Track:
    id: int
    position_m: NDArray[np.float64]
    velocity_mps: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    hits: int = 1  # scans with a detection
    misses: int = 0  # consecutive scans without one
    n_legs: int = 2  # legs of its last detection
    score: float = 1.0  # of its last detection

    @property
    def range_m(self) -> float:
        return float(np.linalg.norm(self.position_m))


@dataclass(frozen=True, kw_only=True)
class Detection:
    position_m: NDArray[np.float64]
    n_legs: int = 2
    score: float = 1.0


class PersonTracker:
    def __init__(self, config: TrackerConfig = TrackerConfig()) -> None:
        self.config = config
        self.tracks: list[Track] = []
        self._next_id = 0
        self._time_s: float | None = None

    def reset(self) -> None:
        self.tracks, self._time_s = [], None

    def update(self, detections: list[Detection], time_s: float) -> list[Track]:
        """Predict every track to `time_s`, match detections to them, start tracks for the rest,
        drop tracks missed more than max_misses times; returns the live tracks."""
        c = self.config
        dt = 0.0 if self._time_s is None else time_s - self._time_s
        if self._time_s is not None and not 0.0 <= dt <= c.max_dt_s:
            self.tracks = []
            dt = 0.0
        self._time_s = time_s
        for t in self.tracks:
            t.position_m = t.position_m + t.velocity_mps * dt
        pairs = sorted((float(np.linalg.norm(t.position_m - d.position_m)), ti, di)
                       for ti, t in enumerate(self.tracks) for di, d in enumerate(detections))
        used_t: set[int] = set()
        used_d: set[int] = set()
        for dist, ti, di in pairs:
            if dist > c.gate_m or ti in used_t or di in used_d:
                continue
            used_t.add(ti)
            used_d.add(di)
            t, d = self.tracks[ti], detections[di]
            new = t.position_m + c.position_gain * (d.position_m - t.position_m)
            if dt > 0:
                v = (1 - c.velocity_gain) * t.velocity_mps + c.velocity_gain * (new - (t.position_m - t.velocity_mps * dt)) / dt
                speed = float(np.linalg.norm(v))
                t.velocity_mps = v * min(1.0, c.max_speed_mps / speed) if speed > 0 else v
            t.position_m, t.hits, t.misses, t.n_legs, t.score = new, t.hits + 1, 0, d.n_legs, d.score
        for ti, t in enumerate(self.tracks):
            if ti not in used_t:
                t.misses += 1
        self.tracks = [t for t in self.tracks if t.misses <= c.max_misses]
        for di, d in enumerate(detections):
            if di not in used_d:
                self.tracks.append(Track(id=self._next_id, position_m=np.asarray(d.position_m, dtype=float).copy(),
                                         n_legs=d.n_legs, score=d.score))
                self._next_id += 1
        return list(self.tracks)


def bearing_rad(p: NDArray[np.float64]) -> float:
    return math.atan2(float(p[1]), float(p[0]))


__all__ = ["Detection", "PersonTracker", "Track", "TrackerConfig", "bearing_rad"]
