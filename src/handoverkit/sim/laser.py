"""A simulated 2D laser scanner (a safety/leg-tracking lidar), ray-cast against the MuJoCo scene.

Beams lie in the horizontal plane at the mount height, counter-clockwise from -fov/2 to +fov/2
about the scanner's x axis (the REP 117 convention). A beam with no valid return - nothing within
range_max, or a hit closer than range_min, where a real scanner is blind - reads +inf.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose, axis_angle_to_quat
from handoverkit.core.scan import LaserScan


@dataclass(frozen=True, kw_only=True)
class LaserScannerConfig:
    """Beam layout, range limits and world mount pose (x, y, height, yaw) of one scanner."""

    name: str = "laser"
    fov_deg: float = 270.0
    n_beams: int = 541  # 0.5 deg resolution over 270 deg
    range_min_m: float = 0.05
    range_max_m: float = 10.0
    noise_sigma_m: float = 0.01
    position_m: tuple[float, float] = (0.0, 0.0)
    height_m: float = 0.3  # shin height, where legs are seen
    yaw_rad: float = 0.0
    # Groups a beam can hit. Group 0 holds the collision geoms in handoverkit's assets; visual-only
    # meshes elsewhere would only duplicate them and cost time.
    geomgroup: tuple[int, int, int, int, int, int] = (1, 0, 0, 0, 0, 0)

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("name must be a non-empty string")
        if not 0.0 < self.fov_deg <= 360.0:
            raise ConfigError(f"fov_deg must be in (0, 360], got {self.fov_deg!r}")
        if not isinstance(self.n_beams, int) or self.n_beams < 2:
            raise ConfigError(f"n_beams must be an integer >= 2, got {self.n_beams!r}")
        if not 0.0 <= self.range_min_m < self.range_max_m:
            raise ConfigError(f"range_min_m must be in [0, range_max_m), got {self.range_min_m!r}")
        if not (math.isfinite(self.range_max_m) and self.range_max_m <= 100.0):
            raise ConfigError(f"range_max_m must be in (range_min_m, 100] m, got {self.range_max_m!r}")
        if not 0.0 <= self.noise_sigma_m <= 0.5:
            raise ConfigError(f"noise_sigma_m must be in [0, 0.5] m, got {self.noise_sigma_m!r}")
        p = np.asarray(self.position_m, dtype=float)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"position_m must be two finite numbers (x, y), got {self.position_m!r}")
        object.__setattr__(self, "position_m", (float(p[0]), float(p[1])))
        if not 0.0 < self.height_m <= 3.0:
            raise ConfigError(f"height_m must be in (0, 3] m, got {self.height_m!r}")
        if not math.isfinite(self.yaw_rad):
            raise ConfigError(f"yaw_rad must be finite, got {self.yaw_rad!r}")
        if len(self.geomgroup) != 6 or any(g not in (0, 1) for g in self.geomgroup):
            raise ConfigError(f"geomgroup must be six 0/1 flags, got {self.geomgroup!r}")

    @property
    def angles_rad(self) -> NDArray[np.float64]:
        half = math.radians(self.fov_deg) / 2
        # A full circle would put the first and last beam on the same ray.
        end = half - math.radians(self.fov_deg) / self.n_beams if self.fov_deg >= 360.0 else half
        return np.linspace(-half, end, self.n_beams)

    @property
    def T_world_scanner(self) -> Pose:
        q = axis_angle_to_quat([0, 0, 1], self.yaw_rad)
        return Pose(position_m=(*self.position_m, self.height_m), quat_wxyz=tuple(q))


class SimLaserScanner:
    """Casts all beams in one `mj_multiRay` call; `exclude_body` is the body the scanner sits on."""

    def __init__(self, model: mujoco.MjModel, config: LaserScannerConfig, *, exclude_body: int = -1) -> None:
        self.model, self.config, self.exclude_body = model, config, int(exclude_body)
        self._angles = config.angles_rad
        self._pose = config.T_world_scanner
        a = self._angles + config.yaw_rad
        self._dirs = np.ascontiguousarray(np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1).ravel())
        self._origin = np.array(self._pose.position_m)
        self._geomgroup = np.array(config.geomgroup, dtype=np.uint8)
        self._geomid = np.zeros(config.n_beams, dtype=np.int32)
        self._dist = np.zeros(config.n_beams)

    def scan(self, data: mujoco.MjData, rng: np.random.Generator | None = None) -> LaserScan:
        """Ray-cast against the geom poses in `data` (call after mj_step or mj_forward).

        `rng=None` gives noiseless ranges; a seeded generator gives reproducible noise.
        """
        c = self.config
        mujoco.mj_multiRay(self.model, data, self._origin, self._dirs, self._geomgroup, True,
                           self.exclude_body, self._geomid, self._dist, None, c.n_beams, c.range_max_m)
        r = self._dist.copy()
        hit = (self._geomid >= 0) & (r >= 0.0)
        if rng is not None and c.noise_sigma_m > 0:
            r = r + rng.normal(0.0, c.noise_sigma_m, size=r.shape)
        valid = hit & (r >= c.range_min_m) & (r <= c.range_max_m)
        ranges = np.where(valid, r, np.inf)
        return LaserScan(angles_rad=self._angles.copy(), ranges_m=ranges, T_world_scanner=self._pose,
                         timestamp_s=float(data.time), range_min_m=c.range_min_m, range_max_m=c.range_max_m,
                         scanner_name=c.name)


def scan_to_points(scan: LaserScan) -> NDArray[np.float64]:
    """N x 2 points (metres, scanner frame) of the beams that returned; no-return beams are dropped."""
    r = np.asarray(scan.ranges_m, dtype=float)
    a = np.asarray(scan.angles_rad, dtype=float)
    ok = np.isfinite(r)
    return np.stack([r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])], axis=1)


def points_to_world(scan: LaserScan, points_scanner_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lift N x 2 scanner-frame points into N x 3 world points at the scan height."""
    p = np.atleast_2d(np.asarray(points_scanner_m, dtype=float))
    p3 = np.concatenate([p, np.zeros((len(p), 1))], axis=1)
    T = scan.T_world_scanner
    return p3 @ T.rotation.T + np.array(T.position_m)
