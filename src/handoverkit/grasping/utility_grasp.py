"""A top-down parallel-jaw grasp on the part of a lying object that is not meant for the receiver
(the affordance seed, 000: "grasp the non-handle parts associated with the utility affordance and
orient the handle towards the receiver"; containers by their side).

Input: the object's labelled points in the world (a model cloud placed by the pose estimate, or the
observed points), UMD ids. Candidates are jaw centres on the part to hold, each with a closing
direction in the horizontal plane every 15 degrees; the points within the fingers' width of the
closing line, at the height the pads close, must fit the opening with a margin on each side, and
the jaws must not close within `handle_clearance_m` of the handle (the receiver's part). The best
candidate is the one nearest the middle of the part with the narrowest grip. When the part itself
does not fit the jaws (a spatula's wide, flat blade), the nearest fitting point towards it is taken.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import AFFORDANCE_ID
from handoverkit.core.errors import ConfigError, PlanningError
from handoverkit.core.geometry import Pose, matrix_to_quat

UTILITY_IDS = tuple(AFFORDANCE_ID[a] for a in ("cut", "scoop", "pound", "support"))
LEVELS_BELOW_TOP_M = (0.015, 0.025, 0.035, 0.045)  # pad heights tried below the part's top
WIDTH_WEIGHT = 1.5  # metres of distance from the part's middle worth one metre of grip width
GRASP_ID, CONTAIN_ID, WRAP_ID = AFFORDANCE_ID["grasp"], AFFORDANCE_ID["contain"], AFFORDANCE_ID["wrap-grasp"]


@dataclass(frozen=True, kw_only=True)
class UtilityGraspConfig:
    aperture_m: float = 0.08  # widest opening of the jaws
    margin_m: float = 0.008  # each open jaw clears the object by this much
    finger_half_width_m: float = 0.011  # half the pads' width along the closing line's normal
    pad_height_m: float = 0.018  # the pads' vertical extent below the tool centre
    table_clearance_m: float = 0.012  # the tool centre stays this far above the table
    # Narrower than this the closed jaws cannot tell the part from nothing (the spine's hold sensing
    # needs 4 mm): a thin wall taken alone would read as a missed grasp.
    min_width_m: float = 0.006
    parallel_tolerance_m: float = 0.01  # extents under the pads' strips differ at most this much
    min_overlap_m: float = 0.006  # the part rises this far into the pads' vertical span
    finger_thickness_m: float = 0.012  # of one finger along the closing line
    finger_gap_m: float = 0.025  # a finger fits into a gap this wide between parts
    handle_clearance_m: float = 0.02  # the jaws leave the handle (the receiver's part) alone
    max_centres: int = 48

    def __post_init__(self) -> None:
        for name in ("aperture_m", "margin_m", "finger_half_width_m", "pad_height_m", "handle_clearance_m"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)!r}")
        if self.max_centres < 1:
            raise ConfigError("max_centres must be at least 1")


@dataclass(frozen=True, kw_only=True)
class UtilityGrasp:
    grasp: Pose  # tool centre point, z down along the approach, y along the closing axis
    width_m: float  # the object's extent between the jaws
    part: str  # "utility", "rim", "top"; "handle-end" or "nearest" when the part does not fit


def _part_to_hold(labels: NDArray, points: NDArray) -> tuple[NDArray[np.bool_], str]:
    present = set(int(v) for v in np.unique(labels))
    utility = np.isin(labels, UTILITY_IDS)
    if utility.any():
        return utility, "utility"
    if CONTAIN_ID in present:  # an open container: the rim of its wall
        wall = np.isin(labels, (CONTAIN_ID, WRAP_ID))
        top = points[wall, 2].max()
        return wall & (points[:, 2] > top - 0.012), "rim"
    top = points[:, 2].max()  # closed (a bottle): its top, the cap and neck
    return points[:, 2] > top - 0.03, "top"


def _slab(points: NDArray, centre: NDArray, y: NDArray, cfg: UtilityGraspConfig) -> tuple[NDArray, NDArray, NDArray]:
    """What `_fit` needs at every pad height of one closing line: the points' offsets from the
    centre, the line's normal, and which points lie within the fingers' width of the line."""
    d = points[:, :2] - centre[:2]
    x = np.array([-y[1], y[0]])
    # The fingers' width plus the margin: a point cloud samples a surface, and a handle corner the
    # samples happen to miss must not let a finger land on it.
    return d, x, np.abs(d @ x) < cfg.finger_half_width_m + cfg.margin_m


def _fit(points: NDArray, centre: NDArray, y: NDArray, z_pad: float, cfg: UtilityGraspConfig,
         extent_only: bool = False, slab: tuple[NDArray, NDArray, NDArray] | None = None) -> tuple[float, float] | None:
    """(width, offset of the object's middle along y) between jaws closing along y at `centre`, or
    None; `extent_only`: the run's width whether or not the jaws could take it. `slab`: `_slab` of
    the same points, centre and line, worked out once for several pad heights."""
    d, x, near_line = _slab(points, centre, y, cfg) if slab is None else slab
    # Only what reaches well into the pads' height is squeezed (a blade lying flat below them is not).
    in_slab = near_line & (points[:, 2] > z_pad - cfg.pad_height_m / 2 + cfg.min_overlap_m)
    if in_slab.sum() < 3:
        return None
    s = d[in_slab] @ y[:2]
    # Jaws slide down over the part's sides: only the run of points around the centre counts; a gap
    # of a finger's thickness and the margins lets a jaw pass between it and the next part.
    order = np.sort(s)
    runs = np.split(order, np.nonzero(np.diff(order) > cfg.finger_gap_m)[0] + 1)
    run = min(runs, key=lambda r: 0.0 if r[0] <= 0.0 <= r[-1] else min(abs(r[0]), abs(r[-1])))
    lo, hi = float(run[0]), float(run[-1])
    if extent_only:
        return hi - lo, (lo + hi) / 2
    # Where the open fingers come down, just beyond each end of the run, nothing may stand (a
    # pinch across a corner would land a finger on the object's top).
    beyond = (s > hi) & (s <= hi + cfg.margin_m + cfg.finger_thickness_m)
    before = (s < lo) & (s >= lo - cfg.margin_m - cfg.finger_thickness_m)
    if beyond.sum() > 2 or before.sum() > 2:
        return None
    width = hi - lo
    if width + 2 * cfg.margin_m > cfg.aperture_m or width < cfg.min_width_m:
        return None
    # Across the pads' width, every strip must hold that much between the jaws: a thin wall lying
    # oblique to the closing line fills the slab's run from corner to corner but is squeezed flat
    # to its own thickness, which the closed jaws cannot tell from nothing.
    off = (d[in_slab] @ x)[(s >= lo) & (s <= hi)]
    s_run = s[(s >= lo) & (s <= hi)]
    # Each strip must also be backed by the part (no pad hanging over an end or a corner) with
    # about the same extent: parallel faces between the pads, not a corner or a rounded end.
    edges = np.linspace(-cfg.finger_half_width_m, cfg.finger_half_width_m, 4)
    extents = []
    for a, b in zip(edges[:-1], edges[1:]):
        strip = s_run[(off >= a) & (off < b)]
        if len(strip) < 3:
            return None
        extents.append(float(strip.max() - strip.min()))
    if min(extents) < cfg.min_width_m or max(extents) - min(extents) > cfg.parallel_tolerance_m:
        return None
    return width, (lo + hi) / 2


def _handle_throat(handle: NDArray, utility_centre: NDArray) -> NDArray[np.float64]:
    """Handle points 1.5-4 cm from the handle's end nearest the utility part, along its axis."""
    c = handle.mean(axis=0)
    xy = handle[:, :2] - c[:2]
    axis = np.linalg.svd(xy, full_matrices=False)[2][0]
    if axis @ (utility_centre[:2] - c[:2]) < 0:
        axis = -axis
    s = xy @ axis
    near = (s > s.max() - 0.04) & (s < s.max() - 0.015)
    return handle[near] if near.any() else handle[np.argsort(-s)[:10]]


def plan_utility_grasp(points_m: NDArray, labels: NDArray, *, table_z_m: float,
                       config: UtilityGraspConfig = UtilityGraspConfig()) -> UtilityGrasp:
    """The best top-down grasp; PlanningError when no point of the object fits between the jaws."""
    pts, lab = np.asarray(points_m, dtype=float), np.asarray(labels)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) != len(lab) or len(pts) < 10:
        raise PlanningError(f"a grasp needs at least 10 labelled object points (N x 3 with N labels), got {pts.shape}")
    cfg = config
    hold, part = _part_to_hold(lab, pts)
    handle = pts[lab == GRASP_ID] if part == "utility" else np.zeros((0, 3))
    target = pts[hold].mean(axis=0)
    rng = np.random.default_rng(0)

    part_pts = pts[hold]

    def search(candidates: NDArray, name: str, keep_off_handle: bool = True) -> UtilityGrasp | None:
        best, best_key = None, None
        for c in candidates:
            below = pts[np.linalg.norm(pts[:, :2] - c[:2], axis=1) < cfg.finger_half_width_m, 2]
            if len(below) == 0:
                continue  # a centroid in empty space (a ring's, a rim's): nothing to close on here
            top = below.max()
            levels = sorted({max(top - depth, table_z_m + cfg.table_clearance_m) for depth in LEVELS_BELOW_TOP_M},
                            reverse=True)
            for deg in yaws_deg:
                y = np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg)), 0.0])
                slab = _slab(pts, c, y, cfg)
                fits = [(z, _fit(pts, c, y, z, cfg, slab=slab)) for z in levels]
                if fits[0][1] is None:
                    continue
                # The pads close where the part is widest (a round head squeezed above its equator
                # pops out upwards): the highest level that reaches the widest extent seen.
                widest = max(f[0] for _, f in fits if f is not None)
                z_pad, (width, offset) = next((z, f) for z, f in fits if f is not None and f[0] >= widest - 0.002)
                if name != "rim":  # (a thin wall is squeezed itself, whatever its flare below)
                    probe = _fit(part_pts, c, y, levels[-1], cfg, extent_only=True)  # the part alone
                    if probe is not None and probe[0] > width + 0.003:
                        continue  # wider below the pads than the jaws open: squeezed, it would slip out downwards
                centre = np.array([c[0], c[1], z_pad]) + offset * y
                if keep_off_handle and len(handle) and \
                        np.linalg.norm(handle[:, :2] - centre[:2], axis=1).min() < cfg.handle_clearance_m:
                    continue
                # Near the part's middle, and narrow: a wide grip on a heavy head twists out of the jaws.
                key = float(np.linalg.norm(centre[:2] - target[:2])) + WIDTH_WEIGHT * width
                if best_key is None or key < best_key:
                    z = np.array([0.0, 0.0, -1.0])
                    R = np.column_stack([np.cross(y, z), y, z])
                    best_key = key
                    best = UtilityGrasp(grasp=Pose(position_m=tuple(centre), quat_wxyz=tuple(matrix_to_quat(R))),
                                        width_m=width, part=name)
        return best

    # Closing directions every 15 deg, and along and across the part's own axes (a lying cylinder
    # fits the jaws across it, but not 7 degrees off).
    xy = pts[hold][:, :2] - pts[hold][:, :2].mean(axis=0)
    major = np.linalg.svd(xy, full_matrices=False)[2][0] if len(xy) >= 2 else np.array([1.0, 0.0])
    own = float(np.degrees(np.arctan2(major[1], major[0])))
    yaws_deg = sorted({float(d) for d in range(0, 180, 15)} | {own % 180.0, (own + 90.0) % 180.0})
    cand = pts[hold]
    if len(cand) > cfg.max_centres:
        cand = cand[rng.choice(len(cand), cfg.max_centres, replace=False)]
    found = search(np.vstack([target[None], cand]), part)
    if found is None and len(handle) >= 10:
        # Too wide or too flat to pinch off the table (a spatula's or a knife's blade): the handle's
        # end at the utility part, the rest of the handle left to the receiver.
        found = search(_handle_throat(handle, target), "handle-end", keep_off_handle=False)
    if found is None:
        others = pts[np.argsort(np.linalg.norm(pts - target, axis=1))][: 4 * cfg.max_centres: 4]
        found = search(others, "nearest", keep_off_handle=False)
    if found is None:
        raise PlanningError(f"no point of the object fits between the jaws ({cfg.aperture_m * 100:.0f} cm opening)")
    return found


__all__ = ["UtilityGrasp", "UtilityGraspConfig", "plan_utility_grasp"]
