"""One 2D laser sweep: the data type a scanner produces and the receiver perception reads,
whether the scan comes from the simulator or a real safety lidar."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.geometry import Pose


@dataclass(frozen=True, kw_only=True)
class LaserScan:
    """One sweep. `ranges_m[i]` lies along `angles_rad[i]` in the scanner frame; +inf means no return."""

    angles_rad: NDArray[np.float64]
    ranges_m: NDArray[np.float64]
    T_world_scanner: Pose
    timestamp_s: float = 0.0
    range_min_m: float = 0.0
    range_max_m: float = math.inf
    scanner_name: str = "laser"


__all__ = ["LaserScan"]
