"""What the robot-to-human pipelines perceive (seed 000): the object on the table from one frame of
the table camera (what stands on the table, from depth; the affordance segmenter on that region;
affordance-aware ICP of the labelled points, or a container's pose from its geometry), and what is
kept of it for reports (`PerceptionSnapshot.detail`, `R2HSeen`): the object estimate, the
affordance map it came from, the fitted source cloud, and, once the presentation is planned, the
laser scan with the receiver. Nothing here is read by control."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import PerceptionError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.pipelines.robot_to_human.config import RobotToHumanConfig


@dataclass(frozen=True, kw_only=True)
class ObjectEstimate:
    """What perception found: the labelled points seen and the pose of the matched source."""

    points_m: NDArray[np.float64]  # N x 3 world, the object's observed points
    labels: NDArray[np.uint8]  # N UMD ids
    labels_present: frozenset[int]
    T_world_object: Pose  # the source cloud's object frame (handle at -x, opening at +z)
    source: str


@dataclass(frozen=True, kw_only=True)
class R2HSeen:
    """One look of the table camera and what the pipeline made of it (world frame)."""

    estimate: ObjectEstimate
    affordance_px: NDArray[np.uint8]  # H x W UMD ids of the frame, 0 outside the segmenter's crop
    crop_px: tuple[int, int, int, int]  # the segmenter's crop: u0, v0, u1, v1 (end exclusive)
    model_points_m: NDArray[np.float64] | None = None  # M x 3 world: the source cloud at the fitted pose (None: container geometry)
    model_labels: NDArray[np.uint8] | None = None  # M UMD ids of the source cloud
    # Set when the presentation is planned (after the pick): the sweep and what was found in it.
    scan: LaserScan | None = None
    receiver_m: NDArray[np.float64] | None = None  # (2,) world x, y of the receiver
    handover_location_m: NDArray[np.float64] | None = None  # (3,) world, where the object's centre is presented


@dataclass(frozen=True, kw_only=True)
class TableLook:
    """One look of the table camera, for the report: the frame, its affordance map and the
    segmenter's crop, and the fitted source cloud (None: a container's pose from its geometry)."""

    frame: RGBDFrame
    affordance_px: NDArray[np.uint8]
    crop_px: tuple[int, int, int, int]
    model_points_m: NDArray[np.float64] | None = None
    model_labels: NDArray[np.uint8] | None = None


def locate_object(frame: RGBDFrame, *, base_m: NDArray[np.float64], table_z: float, segmenter: Any,
                  sources: dict[str, Any], method: str, config: RobotToHumanConfig
                  ) -> tuple[ObjectEstimate, TableLook, list[dict[str, Any]]]:
    """The object from one frame of the table camera: what stands on the table (from depth), the
    affordance segmenter on that region, the labelled points matched by affordance-aware ICP (or a
    container's pose from its geometry). With the look for the report and the trace's notes."""
    from handoverkit.perception.affordance_icp import affordance_icp, present_labels, select_source
    from handoverkit.perception.pointcloud import deproject_pixels

    cfg = config
    depth = np.nan_to_num(np.asarray(frame.depth_m, dtype=np.float32), nan=0.0)
    v, u = np.nonzero((depth > 0) & (depth < cfg.max_object_range_m))
    T = frame.T_world_camera
    pts = deproject_pixels(u, v, depth[v, u], frame.intrinsics) @ T.rotation.T + np.asarray(T.position_m)
    # What stands on the table top (3 mm to 40 cm above it), the arm's own column left out:
    # the object's support, model-free; the segmenter then only labels its parts.
    base = np.asarray(base_m)
    on_table = (pts[:, 2] > table_z + 0.003) & (pts[:, 2] < table_z + 0.4)
    on_table &= np.linalg.norm(pts[:, :2] - base[:2], axis=1) > cfg.robot_base_radius_m
    if int(on_table.sum()) < cfg.min_object_pixels:
        raise PerceptionError(f"{int(on_table.sum())} pixels stand on the table (at least {cfg.min_object_pixels} "
                              "needed): no object in view of the table camera")
    near = np.linalg.norm(pts[:, :2] - np.median(pts[on_table, :2], axis=0), axis=1) < 0.3
    support = on_table & near
    u, v, pts = u[support], v[support], pts[support]
    # Only what touches the table: the arm at its home pose hangs into that window in some views
    # (a mug's frame held 1,700 arm pixels 35 cm up beside its 6,000), and the segmenter labels it.
    standing = touching_table(pts, table_z)
    if int(standing.sum()) >= cfg.min_object_pixels:
        u, v, pts = u[standing], v[standing], pts[standing]
    label_map, crop = segment_region(segmenter, frame.rgb, depth, u, v, cfg.crop_margin,
                                     focal_px=0.5 * (frame.intrinsics.fx_px + frame.intrinsics.fy_px))
    labels = label_map[v, u]
    keep = labels > 0
    if int(keep.sum()) < cfg.min_object_pixels:
        raise PerceptionError(f"the segmenter labelled {int(keep.sum())} of the object's {len(u)} pixels "
                              f"(at least {cfg.min_object_pixels} needed)")
    pts, lab = pts[keep], labels[keep].astype(np.uint8)
    seen = frozenset(present_labels(lab))
    if select_source(seen, "rule", sources) is sources["rule:container"]:
        estimate, note = container_estimate(pts, lab, seen, table_z)
        return estimate, TableLook(frame=frame, affordance_px=label_map, crop_px=crop), [note]
    source = select_source(seen, "observation" if method == "observation" else "rule", sources)
    est = affordance_icp(pts, lab, source, config=_icp_config())
    # for the report: the source cloud where the fit put it
    look = TableLook(frame=frame, affordance_px=label_map, crop_px=crop,
                     model_points_m=est.T_frame_object.transform_points(source.points_m), model_labels=source.labels)
    return ObjectEstimate(points_m=pts, labels=lab, labels_present=seen, T_world_object=est.T_frame_object,
                          source=source.name), look, []


def container_estimate(pts: NDArray, lab: NDArray, seen: frozenset[int], table_z: float
                       ) -> tuple[ObjectEstimate, dict[str, Any]]:
    """A container (what the rule's test calls one: wrap-grasp, or contain without grasp): its
    pose from the geometry of its points (perception/container_pose.py), upright on the table
    with its handle, if one sticks out of its body, at the frame's -x; not by ICP on a source,
    which the segmenter's container labels tilted by 15-177 deg, and whose generic cup has no
    handle. The methods then act on what was found: a container with a handle is grasp +
    contain (the mug's combination), one without keeps the container affordances seen.
    With the trace's note of what was found."""
    from handoverkit.perception.container_pose import container_pose

    found = container_pose(pts, table_z_m=table_z)
    handle = found.handle_azimuth_rad
    acts_on = frozenset({1, 4}) if handle is not None else frozenset(seen & {4, 7})
    note = {"container": {"seen": sorted(seen), "handle_deg": None if handle is None else round(math.degrees(handle), 1),
                          "sticking_out": found.handle_points, "concentration": round(found.concentration, 2),
                          "radius_cm": round(100 * found.radius_m, 1)}}
    return ObjectEstimate(points_m=pts, labels=lab, labels_present=acts_on, T_world_object=found.T_world_object,
                          source="container-geometry"), note


def segment_region(segmenter: Any, rgb: NDArray[np.uint8], depth: NDArray[np.float32], u: NDArray, v: NDArray,
                   crop_margin: float, *, focal_px: float | None = None
                   ) -> tuple[NDArray[np.uint8], tuple[int, int, int, int]]:
    """Affordance ids for the whole frame, segmented on a crop around the pixels (u, v) grown by
    `crop_margin` a side: the object then fills the net's input instead of a few of its pixels.
    With the crop (u0, v0, u1, v1), end exclusive."""
    h, w = depth.shape
    u0, u1 = np.percentile(u, [1, 99])
    v0, v1 = np.percentile(v, [1, 99])
    half = 0.5 * max(u1 - u0, v1 - v0) * (1 + 2 * crop_margin) + 8
    cu, cv = (u0 + u1) / 2, (v0 + v1) / 2
    a, b = int(max(0, cu - half)), int(min(w, cu + half + 1))
    c, d = int(max(0, cv - half)), int(min(h, cv + half + 1))
    out = np.zeros((h, w), np.uint8)
    out[c:d, a:b] = segmenter.segment(np.ascontiguousarray(rgb[c:d, a:b]), np.ascontiguousarray(depth[c:d, a:b]),
                                      focal_px=focal_px)
    return out, (a, c, b, d)


def touching_table(pts: NDArray, table_z: float, voxel_m: float = 0.015, touch_m: float = 0.015) -> NDArray[np.bool_]:
    """Which points belong to a connected part (26-connected `voxel_m` cells) with a point within
    `touch_m` of the table top: an object on the table, not something hovering above it."""
    from scipy import ndimage

    cells = np.floor((pts - pts.min(axis=0)) / voxel_m).astype(int)
    grid = np.zeros(cells.max(axis=0) + 1, bool)
    grid[tuple(cells.T)] = True
    parts, _ = ndimage.label(grid, structure=np.ones((3, 3, 3)))
    of_point = parts[tuple(cells.T)]
    out: NDArray[np.bool_] = np.isin(of_point, np.unique(of_point[pts[:, 2] < table_z + touch_m]))
    return out


def _icp_config():
    from handoverkit.perception.affordance_icp import AffordanceICPConfig

    return AffordanceICPConfig(up_m=(0.0, 0.0, 1.0))  # the points are in the world: z is up


__all__ = ["ObjectEstimate", "R2HSeen", "TableLook", "container_estimate", "locate_object", "segment_region",
           "touching_table"]
