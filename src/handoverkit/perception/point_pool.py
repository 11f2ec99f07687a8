"""Points of frames too sparse for a fit on their own, pooled over a few frames.

A thin or dark object (a marker, a badge holder on the palm) leaves a depth frame a handful of
points, too few for a box. A frame with fewer than `below_points` points adds them (world frame)
to those of up to `frames - 1` earlier such frames taken while an anchor (the giver's hand) stayed
within `still_m`; a frame with enough points of its own empties the pool.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError


class PointPool:
    def __init__(self, *, below_points: int, frames: int, still_m: float) -> None:
        if below_points < 0 or frames < 1 or not still_m > 0:
            raise ConfigError(f"a point pool needs below_points >= 0, frames >= 1 and still_m positive; got {below_points}, "
                              f"{frames}, {still_m}")
        self.below_points, self.max_frames, self.still_m = below_points, frames, still_m
        self.frames: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []  # (anchor, points), world

    def add(self, anchor_m: NDArray[np.float64], points_m: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """The pooled points (N x 3, world) with this frame's, or None when this frame has enough
        points of its own (the pool then starts afresh)."""
        if len(points_m) >= self.below_points:
            self.frames = []
            return None
        anchor = np.asarray(anchor_m)
        kept = [(p, q) for p, q in self.frames if np.linalg.norm(p - anchor) <= self.still_m]
        self.frames = (kept + [(anchor, np.asarray(points_m).reshape(-1, 3))])[-self.max_frames:]
        return np.concatenate([q for _, q in self.frames])


__all__ = ["PointPool"]
