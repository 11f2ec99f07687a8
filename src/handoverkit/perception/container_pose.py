"""The pose of a container standing on the table, from the geometry of its points: its axis, and
the direction of its handle where it has one (the rule of the affordance seed, 000, III-A-2: a
container upright; a mug also with its handle towards the receiver).

Why not the affordance-aware ICP: with the rule method's generic cup (no handle) and the labels
the segmenter gives a mug or a bowl (contain where the wall is wrap-grasp, scoop on a mug's body,
the handle labelled contain), ICP tilted the cup by 15-177 deg, and a cup without a handle cannot
say where a mug's handle is (docs/robot_to_human.md). What a container standing on the table
shows instead is plain geometry:

- its axis is the table's normal (it stands on its base: what `locate` found is its support);
- its body is a surface of revolution about that axis: a circle fitted to the points' horizontal
  positions (the points farther than `circle_residual_m`, or 2.5 median residuals, from the last
  circle left out, a few rounds) gives the axis's place;
- a handle is what sticks out of the body: per height slice the body's radius is a percentile of
  the points' distances from the axis; points `handle_min_m` to `handle_max_m` beyond it stick
  out (farther is not the object: a stray depth pixel, something beside it; higher than the
  body is not its handle: the arm, in some views). They are a handle
  when there are enough of them (`min_handle_points`, `min_handle_fraction` of all) and they lie
  on one side (the mean resultant length of their azimuths at least `min_concentration`; a
  tapered bowl's wall or edge pixels spread round the axis). The handle's direction is their
  mean azimuth.

The object frame returned is the models' (`perception.affordance_models`): z up along the axis,
the handle at -x; with no handle the yaw is arbitrary (world x).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.geometry import Pose, axis_angle_to_quat


@dataclass(frozen=True, kw_only=True)
class ContainerConfig:
    min_height_m: float = 0.01  # points lower than this above the table are left out (its edge, shadows)
    circle_rounds: int = 5
    circle_residual_m: float = 0.004
    slice_m: float = 0.01  # height slices for the body's radius
    body_percentile: float = 60.0  # of the slice's distances from the axis: the body's radius there
    handle_min_m: float = 0.012  # beyond the body's radius: sticking out
    handle_max_m: float = 0.035  # farther than this is not the object
    min_handle_points: int = 50
    min_handle_fraction: float = 0.01
    min_concentration: float = 0.8
    min_points: int = 50

    def __post_init__(self) -> None:
        if not 0 < self.handle_min_m < self.handle_max_m:
            raise ConfigError(f"need 0 < handle_min_m < handle_max_m, got {self.handle_min_m}, {self.handle_max_m}")
        if not (0 < self.body_percentile < 100 and 0 < self.min_concentration <= 1 and 0 <= self.min_handle_fraction < 1):
            raise ConfigError("body_percentile must be in (0, 100), min_concentration in (0, 1], "
                              "min_handle_fraction in [0, 1)")
        if self.circle_rounds < 1 or self.min_points < 10 or self.slice_m <= 0 or self.circle_residual_m <= 0:
            raise ConfigError("circle_rounds >= 1, min_points >= 10, slice_m and circle_residual_m positive")


@dataclass(frozen=True, kw_only=True)
class ContainerPose:
    T_world_object: Pose  # z up along the axis, the handle (if any) at -x
    radius_m: float  # of the fitted circle
    handle_azimuth_rad: float | None  # world direction from the axis to the handle; None: no handle
    handle_points: int  # points sticking out of the body
    concentration: float  # their azimuths' mean resultant length (1: all on one side)


def _circle(xy: NDArray) -> tuple[NDArray[np.float64], float]:
    """Least-squares circle (algebraic fit): centre, radius."""
    A = np.c_[2 * xy, np.ones(len(xy))]
    sol, *_ = np.linalg.lstsq(A, (xy ** 2).sum(axis=1), rcond=None)
    centre = np.asarray(sol[:2], dtype=float)
    return centre, math.sqrt(max(float(sol[2] + centre @ centre), 0.0))


def container_pose(points_m: NDArray, *, table_z_m: float, config: ContainerConfig = ContainerConfig()) -> ContainerPose:
    """The pose of a container standing on the table (z up) from its world points; see the module docstring."""
    cfg = config
    P = np.asarray(points_m, dtype=float)
    P = P[np.isfinite(P).all(axis=1) & (P[:, 2] > table_z_m + cfg.min_height_m)]
    if len(P) < cfg.min_points:
        raise PerceptionError(f"{len(P)} points of the container above the table (at least {cfg.min_points} needed)")
    xy = P[:, :2]
    keep = np.ones(len(P), bool)
    for _ in range(cfg.circle_rounds):
        centre, radius = _circle(xy[keep])
        residual = np.abs(np.linalg.norm(xy - centre, axis=1) - radius)
        keep = residual < max(cfg.circle_residual_m, 2.5 * float(np.median(residual[keep])))
        if int(keep.sum()) < cfg.min_points:
            raise PerceptionError("the container's points fit no circle about a vertical axis")
    dist = np.linalg.norm(xy - centre, axis=1)
    out = np.zeros(len(P))
    for z0 in np.arange(P[:, 2].min(), P[:, 2].max(), cfg.slice_m):
        m = (P[:, 2] >= z0) & (P[:, 2] < z0 + cfg.slice_m)
        if int(m.sum()) >= 10:
            out[m] = dist[m] - np.percentile(dist[m], cfg.body_percentile)
    # Only beside the body: what sticks out above it (the arm, in some views) is not its handle.
    top = float(np.percentile(P[keep, 2], 98)) + cfg.slice_m
    sticking = (out > cfg.handle_min_m) & (out < cfg.handle_max_m) & (P[:, 2] < top)
    az = np.arctan2(xy[sticking, 1] - centre[1], xy[sticking, 0] - centre[0])
    n = int(sticking.sum())
    s, c = (float(np.sin(az).mean()), float(np.cos(az).mean())) if n else (0.0, 0.0)
    concentration = math.hypot(s, c)
    handle = (math.atan2(s, c) if n >= max(cfg.min_handle_points, cfg.min_handle_fraction * len(P))
              and concentration >= cfg.min_concentration else None)
    yaw = 0.0 if handle is None else handle + math.pi  # the frame's -x towards the handle
    height = float(P[:, 2].max() - table_z_m)
    T = Pose(position_m=(float(centre[0]), float(centre[1]), table_z_m + 0.5 * height),
             quat_wxyz=tuple(axis_angle_to_quat(np.array([0.0, 0.0, 1.0]), yaw)))
    return ContainerPose(T_world_object=T, radius_m=radius, handle_azimuth_rad=handle, handle_points=n,
                         concentration=concentration)


__all__ = ["ContainerConfig", "ContainerPose", "container_pose"]
