"""Depth-driven grasp quality for a parallel-jaw gripper over a support plane (issue 27): a grasp
must lie on a surface that stands out from the table, on an object that does not enter from the
image border (the robot's own arm and hand do), with a cross-section the open jaws can close on.

Stages, all from depth and intrinsics (no colour, no network):
1. the support plane (`perception.support_plane`), every pixel's height above it;
2. object surface = pixels higher than 3 sigma of the sensor's axial noise, split into 8-connected
   components; missing depth enclosed by a component belongs to it (shiny or dark parts);
3. a component is rejected when it touches the border region (the image's outer pixels and the
   missing depth connected to them: a robot part too close for the sensor is missing, not high)
   or is joined to it through raised or missing pixels (holes cut a finger into pieces),
   when it is smaller than `min_area_m2`, or when no pixel of it admits a grasp (4);
4. a grasp at pixel p closing along image direction theta is feasible when, on the row of the
   object through p along theta: both jaws start outside the object (the object's extent from p
   on either side is at most half the opening minus a clearance), the faces the pads meet are
   within the friction cone over the pad's width (the run's ends shift by at most
   mu * half the pad width between the pad's two edges), and a finger fits beside the object
   (free table for a finger's thickness plus the clearance beyond each end).
   Lengths are metres: a pixel spans z / f metres at depth z.

The gate (T x H x W, one layer per theta) is 0 where the grasp is infeasible or off every accepted
component, and otherwise the grasp's centring on its closing chord (1 at the middle, falling to 0
at the ends: the jaws close symmetrically); `learning.hanet.predict.predict_grasps` multiplies HANet's maps by it and,
where the net shows no preference on any feasible pixel, falls back to `geometric_grasps`.

Gripper numbers: the Franka Hand's 80 mm stroke (40 mm a finger) and the project's parallel-jaw
model (`sim/effectors/parallel_jaw.py`: 18 mm wide pads, 14 mm thick fingers).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.perception.support_plane import (
    PlaneFitConfig,
    SupportPlane,
    back_project,
    clean_depth,
    fit_support_plane,
)

__all__ = ["MODES", "Component", "DepthQuality", "DepthQualityConfig", "GeometricGrasp", "GripperGeometry",
           "depth_quality", "geometric_grasps", "quality_for_mode"]

MODES = ("auto", "tabletop", "off")
Mode = Literal["auto", "tabletop", "off"]


@dataclass(frozen=True, kw_only=True)
class GripperGeometry:
    opening_m: float = 0.08  # Franka Hand stroke: 80 mm between the open fingers
    # Per side: 3 lateral sigmas of a depth edge (Nguyen et al.: 0.8 px, 1.3 mm/px at 0.7 m: 3 mm) + 2 mm of
    # robot positioning error.
    clearance_m: float = 0.005
    pad_width_m: float = 0.018  # across the closing direction
    finger_thickness_m: float = 0.014  # along the closing direction: the table space a finger descends into
    friction_coefficient: float = 0.5  # a pad face tilted by more than atan(0.5) = 27 deg slips

    def __post_init__(self) -> None:
        vals = (self.opening_m, self.clearance_m, self.pad_width_m, self.finger_thickness_m, self.friction_coefficient)
        if not all(np.isfinite(v) and v >= 0 for v in vals) or self.opening_m <= 2 * self.clearance_m:
            raise ConfigError(f"gripper geometry must be finite and >= 0 with opening > 2 x clearance, got {vals}")


@dataclass(frozen=True, kw_only=True)
class DepthQualityConfig:
    plane: PlaneFitConfig = field(default_factory=PlaneFitConfig)
    gripper: GripperGeometry = field(default_factory=GripperGeometry)
    height_sigmas: float = 3.0  # object surface: higher than this many axial sigmas above the plane
    min_area_m2: float = 1e-4  # 1 cm^2, a 1 cm cube's top (56 px at 0.7 m): smaller blobs are noise
    border_px: int = 2  # outer pixels counted as the border (real sensors' outermost pixels are unreliable)
    edge_px: int = 2  # a grasp point keeps this far from the object's outline (Kinect: 1 px mixed edge + jitter)

    def __post_init__(self) -> None:
        if not (self.height_sigmas > 0 and self.min_area_m2 >= 0 and self.border_px >= 0 and self.edge_px >= 0):
            raise ConfigError(f"height_sigmas > 0, min_area_m2, border_px, edge_px >= 0 required, got "
                              f"{self.height_sigmas}, {self.min_area_m2}, {self.border_px}, {self.edge_px}")


@dataclass(frozen=True, kw_only=True)
class Component:
    label: int  # value in DepthQuality.labels
    area_px: int
    area_m2: float  # sum over its pixels of (z / f)^2
    centroid_px: tuple[float, float]  # (u, v)
    height_m: float  # 90th percentile of its height above the plane
    minor_axis_deg: float  # image direction (counter-clockwise from +u) of its narrow side, in (-90, 90]
    accepted: bool
    reason: str  # why rejected ("border", "small", "too wide"); "" when accepted


@dataclass(frozen=True, kw_only=True)
class GeometricGrasp:
    pixel: tuple[int, int]  # (u, v)
    theta_deg: float  # closing direction in the image, counter-clockwise from +u
    label: int  # the component it grasps


@dataclass(frozen=True, kw_only=True)
class DepthQuality:
    plane: SupportPlane | None
    thetas_deg: tuple[float, ...]
    # T x H x W in [0, 1]: > 0 where a grasp of that theta is feasible on an accepted component, 1 where it is
    # also centred between the jaws (symmetric closing; an off-centre grasp pushes the object and, near an
    # edge, depends on how well depth and colour are registered)
    gate: NDArray[np.float32]
    labels: NDArray[np.int32]  # H x W component label, 0 = no component
    border: NDArray[np.bool_]  # H x W border region (outer pixels and missing depth connected to them)
    on_plane: NDArray[np.bool_]  # H x W pixels within the inlier band of the plane
    components: tuple[Component, ...]
    fallback: tuple[GeometricGrasp, ...]  # one per accepted component, largest first

    @property
    def accepted(self) -> tuple[Component, ...]:
        return tuple(c for c in self.components if c.accepted)

    def summary(self) -> dict[str, object]:
        """JSON-ready description: the plane and each component's verdict."""
        plane = None if self.plane is None else {
            "normal": list(self.plane.normal), "offset_m": self.plane.offset_m,
            "inlier_fraction": self.plane.inlier_fraction, "rms_m": self.plane.rms_m}
        return {"plane": plane, "components": [
            {"label": c.label, "centroid_px": [round(c.centroid_px[0], 1), round(c.centroid_px[1], 1)],
             "area_m2": c.area_m2, "height_m": c.height_m, "accepted": c.accepted, "reason": c.reason}
            for c in self.components]}


def _empty(shape: tuple[int, int], thetas: tuple[float, ...], plane: SupportPlane | None) -> DepthQuality:
    return DepthQuality(plane=plane, thetas_deg=thetas, gate=np.zeros((len(thetas), *shape), np.float32),
                        labels=np.zeros(shape, np.int32), border=np.zeros(shape, bool),
                        on_plane=np.zeros(shape, bool), components=(), fallback=())


def _border_region(valid: NDArray[np.bool_], border_px: int) -> NDArray[np.bool_]:
    from scipy import ndimage

    h, w = valid.shape
    band = np.zeros((h, w), bool)
    b = max(1, border_px)
    band[:b], band[-b:], band[:, :b], band[:, -b:] = True, True, True, True
    lab, _ = ndimage.label(~valid, structure=np.ones((3, 3)))
    touching = np.unique(lab[band & ~valid])
    return band | np.isin(lab, touching[touching > 0])


def _runs(row_mask: NDArray[np.bool_]) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                                                 NDArray[np.int64]]:
    """Per pixel of an H x W mask: the first and last column of its row run, and the free columns
    before and after that run up to the next masked pixel (W where there is none)."""
    h, w = row_mask.shape
    idx = np.broadcast_to(np.arange(w), (h, w))
    big = w * 4
    last_free = np.maximum.accumulate(np.where(~row_mask, idx, -1), axis=1)
    next_free = np.minimum.accumulate(np.where(~row_mask, idx, w)[:, ::-1], axis=1)[:, ::-1]
    last_hit = np.maximum.accumulate(np.where(row_mask, idx, -big), axis=1)
    next_hit = np.minimum.accumulate(np.where(row_mask, idx, big)[:, ::-1], axis=1)[:, ::-1]
    start, end = last_free + 1, next_free - 1
    rows = np.arange(h)[:, None]
    before = np.where(start > 0, start - 1 - last_hit[rows, np.clip(start - 1, 0, w - 1)], big)
    after = np.where(end < w - 1, next_hit[rows, np.clip(end + 1, 0, w - 1)] - end - 1, big)
    return start, end, before, after


def _rotation(theta_deg: float, shape: tuple[int, int]) -> tuple[NDArray[np.float64], tuple[int, int]]:
    """2 x 3 affine (image -> rotated canvas) that turns image direction theta into +u, and the
    canvas size (W, H) that holds the whole rotated image."""
    import cv2

    h, w = shape
    m = np.asarray(cv2.getRotationMatrix2D(((w - 1) / 2, (h - 1) / 2), -theta_deg, 1.0), np.float64)
    c, s = abs(m[0, 0]), abs(m[0, 1])
    cw, ch = int(np.ceil(w * c + h * s)) + 2, int(np.ceil(w * s + h * c)) + 2
    m[0, 2] += (cw - 1) / 2 - (w - 1) / 2
    m[1, 2] += (ch - 1) / 2 - (h - 1) / 2
    return m, (cw, ch)


def _feasible(theta_deg: float, occupied: NDArray[np.bool_], m_per_px: NDArray[np.float32],
              grip: GripperGeometry) -> NDArray[np.float32]:
    """H x W: 0 where a grasp centred on the pixel, closing along theta, fails a test of the module
    doc; else its centring on the closing chord, from 1 at the chord's middle down towards 0 at its ends."""
    import cv2

    h, w = occupied.shape
    m, (cw, ch) = _rotation(theta_deg, (h, w))
    occ = cv2.warpAffine(occupied.astype(np.uint8), m, (cw, ch), flags=cv2.INTER_NEAREST, borderValue=(0.0,)) > 0
    scale = cv2.warpAffine(m_per_px, m, (cw, ch), flags=cv2.INTER_NEAREST, borderValue=(float(np.median(m_per_px)),))
    scale = np.maximum(scale, 1e-6)
    start, end, before, after = _runs(occ)
    col = np.broadcast_to(np.arange(cw), (ch, cw))
    half_room = grip.opening_m / 2 - grip.clearance_m
    fits = occ & (np.maximum(col - start + 0.5, end - col + 0.5) * scale <= half_room)
    need_free = grip.finger_thickness_m + grip.clearance_m
    fits &= (before * scale >= need_free) & (after * scale >= need_free)
    # Pad faces: the run's ends on the rows at the pad's two edges may shift by mu * (half pad width).
    k = np.maximum(1, np.round(grip.pad_width_m / 2 / scale)).astype(np.int64)
    # Each row pair is checked (centre to either edge, and edge to edge over the whole pad): at coarse
    # resolution the pad spans 2 px a side, where the 1 px edge uncertainty alone would pass a 45 deg face.
    rows = np.broadcast_to(np.arange(ch)[:, None], (ch, cw))
    r_lo, r_hi = np.clip(rows - k, 0, ch - 1), np.clip(rows + k, 0, ch - 1)
    ends = {"c": (start, end, occ)}
    for name, r in (("lo", r_lo), ("hi", r_hi)):
        ends[name] = (start[r, col], end[r, col], occ[r, col])
    for a, b, span in (("c", "lo", 1), ("c", "hi", 1), ("lo", "hi", 2)):
        sa, ea, oa = ends[a]
        sb, eb, ob = ends[b]
        tol = grip.friction_coefficient * span * k + 1.0  # + 1 px: a mask edge is only known to a pixel
        fits &= ~(oa & ob) | ((np.abs(sa - sb) <= tol) & (np.abs(ea - eb) <= tol))
    half_chord = (end - start + 1) / 2
    centring = np.where(fits, 1.0 - np.abs(col - (start + end) / 2) / np.maximum(half_chord, 0.5), 0.0)
    centring = np.clip(centring, 0.0, 1.0).astype(np.float32)
    # Back to the image: each image pixel reads the canvas pixel it was moved to.
    v, u = np.mgrid[0:h, 0:w]
    cu = np.clip(np.round(m[0, 0] * u + m[0, 1] * v + m[0, 2]).astype(np.int64), 0, cw - 1)
    cv = np.clip(np.round(m[1, 0] * u + m[1, 1] * v + m[1, 2]).astype(np.int64), 0, ch - 1)
    return np.asarray(centring[cv, cu])


def _minor_axis_deg(us: NDArray[np.float64], vs: NDArray[np.float64]) -> float:
    """Image direction of the smaller principal axis of a pixel set, in (-90, 90] deg."""
    if us.size < 3:
        return 0.0
    cov = np.cov(np.stack([us - us.mean(), vs - vs.mean()]))
    _, vec = np.linalg.eigh(cov)
    du, dv = vec[0, 0], vec[1, 0]  # eigenvector of the smallest eigenvalue
    ang = float(np.degrees(np.arctan2(-dv, du)))  # image up is -v
    while ang <= -90:
        ang += 180
    while ang > 90:
        ang -= 180
    return ang


def depth_quality(depth_m: NDArray[np.floating], intrinsics: tuple[float, float, float, float],
                  thetas_deg: tuple[float, ...] | list[float], config: DepthQualityConfig | None = None) -> DepthQuality:
    """The gate, components and fallback grasps of one depth image (module doc). Without a support
    plane every layer is empty: nothing can be said from depth alone."""
    from scipy import ndimage

    cfg = config or DepthQualityConfig()
    thetas = tuple(float(t) for t in thetas_deg)
    depth = clean_depth(depth_m)
    shape = (int(depth.shape[0]), int(depth.shape[1]))
    plane = fit_support_plane(depth, intrinsics, cfg.plane)
    if plane is None:
        return _empty(shape, thetas, None)
    valid = depth > 0
    pts = back_project(depth, intrinsics)
    height = np.where(valid, plane.height_of(pts), np.nan)
    sigma = np.asarray(cfg.plane.sigma_m(np.where(valid, depth, plane.depth_m)))
    with np.errstate(invalid="ignore"):
        on_plane = valid & (np.abs(height) <= cfg.plane.inlier_sigmas * sigma)
        raised = valid & (height > cfg.height_sigmas * sigma)
    # One isolated pixel above the band is noise, and a one-pixel bridge would merge two objects.
    raised_any = raised
    raised = ndimage.binary_opening(raised, structure=np.ones((3, 3), bool))
    enclosed_missing = ndimage.binary_fill_holes(raised) & ~valid
    objects = raised | enclosed_missing
    border = _border_region(valid, cfg.border_px)
    labels, n = ndimage.label(objects, structure=np.ones((3, 3)))
    labels = labels.astype(np.int32)
    f = (float(intrinsics[0]) + float(intrinsics[1])) / 2
    m_per_px = (np.where(valid, depth, plane.depth_m) / f).astype(np.float32)
    # A part reached from the border through raised or missing pixels enters from it: holes and mixed or
    # dropped edge pixels (a pixel wide on a structured-light sensor) cut a robot finger into pieces, and
    # only the piece at the edge touches it. Closing by one pixel bridges those seams.
    # Missing pixels join only where they are such seams (next to a raised pixel) or a region of their own
    # (too close for the sensor, a shadow): scattered holes on the table must not chain an object to the edge.
    f_px = (float(intrinsics[0]) + float(intrinsics[1])) / 2
    hole_lab, n_holes = ndimage.label(~valid, structure=np.ones((3, 3)))
    hole_area = np.bincount(hole_lab.ravel(), minlength=n_holes + 1)
    big_hole = (hole_area >= cfg.min_area_m2 * (f_px / plane.depth_m) ** 2)[hole_lab] & (hole_lab > 0)
    seam_holes = ~valid & ndimage.binary_dilation(raised_any, structure=np.ones((3, 3), bool))
    seams = ndimage.binary_closing(raised_any | seam_holes | big_hole, structure=np.ones((3, 3), bool))
    reach, _ = ndimage.label(seams | objects, structure=np.ones((3, 3)))
    band = np.zeros(shape, bool)
    b = max(1, cfg.border_px)
    band[:b], band[-b:], band[:, :b], band[:, -b:] = True, True, True, True
    entering = np.isin(reach, np.unique(reach[band & (reach > 0)]))
    touch = ndimage.binary_dilation(border, structure=np.ones((3, 3), bool)) | entering
    touching = set(np.unique(labels[touch & (labels > 0)]).tolist())
    gate = np.zeros((len(thetas), *shape), np.float32)
    interior = ndimage.binary_erosion(objects, structure=np.ones((3, 3), bool), iterations=max(1, cfg.edge_px))
    feasible = [_feasible(t, objects, m_per_px, cfg.gripper) * interior for t in thetas]
    comps: list[Component] = []
    fallback: list[tuple[float, GeometricGrasp]] = []
    slices = ndimage.find_objects(labels)
    for lab in range(1, n + 1):
        sl = slices[lab - 1]
        if sl is None:
            continue
        own = labels[sl] == lab
        vs, us = np.nonzero(own)
        vs_f, us_f = (vs + sl[0].start).astype(np.float64), (us + sl[1].start).astype(np.float64)
        area_m2 = float((m_per_px[sl][own].astype(np.float64) ** 2).sum())
        h_own = height[sl][own]
        h90 = float(np.nanpercentile(h_own, 90)) if np.isfinite(h_own).any() else 0.0
        minor = _minor_axis_deg(us_f, vs_f)
        reason = ""
        if lab in touching:
            reason = "border"
        elif area_m2 < cfg.min_area_m2:
            reason = "small"
        else:
            in_comp = labels == lab
            any_fit = False
            for k in range(len(thetas)):
                fit = (feasible[k] > 0) & in_comp
                gate[k][fit] = feasible[k][fit]
                any_fit |= bool(fit.any())
            # The narrow side's own direction too: the geometric fallback closes across it.
            c_minor = _feasible(minor, objects, m_per_px, cfg.gripper) * interior * in_comp
            if c_minor.any():
                chosen = (c_minor, minor)
            elif any_fit:
                k_best = int(np.argmax([((feasible[k] > 0) & in_comp).sum() for k in range(len(thetas))]))
                chosen = (feasible[k_best] * in_comp, thetas[k_best])
            else:
                reason = "too wide"
            if not reason:
                # Nearest the centroid among the well-centred grasps (half-way or better to the chord's middle).
                cen = chosen[0]
                cv_, cu_ = np.nonzero(cen >= 0.5) if (cen >= 0.5).any() else np.nonzero(cen > 0)
                j = int(np.argmin((cu_ - us_f.mean()) ** 2 + (cv_ - vs_f.mean()) ** 2))
                fallback.append((area_m2, GeometricGrasp(pixel=(int(cu_[j]), int(cv_[j])), theta_deg=chosen[1],
                                                         label=lab)))
        comps.append(Component(label=lab, area_px=int(own.sum()), area_m2=area_m2,
                               centroid_px=(float(us_f.mean()), float(vs_f.mean())), height_m=h90,
                               minor_axis_deg=minor, accepted=not reason, reason=reason))
    fallback.sort(key=lambda item: -item[0])
    return DepthQuality(plane=plane, thetas_deg=thetas, gate=gate, labels=labels, border=border, on_plane=on_plane,
                        components=tuple(comps), fallback=tuple(g for _, g in fallback))


def geometric_grasps(quality: DepthQuality) -> tuple[GeometricGrasp, ...]:
    """One grasp per accepted component (largest first): the feasible pixel nearest its centroid,
    closing across its narrow side where that is feasible, else along the theta with most room."""
    return quality.fallback


def quality_for_mode(mode: str, depth_m: NDArray[np.floating], intrinsics: tuple[float, float, float, float],
                     thetas_deg: tuple[float, ...] | list[float],
                     config: DepthQualityConfig | None = None) -> DepthQuality | None:
    """The depth quality to gate grasps with, or None for HANet's maps as they are.

    off: None. tabletop: always the gate (no accepted component means no grasp). auto: the gate when
    a support plane is found and at least one component is accepted; otherwise None, which keeps a
    hand-held view (no table under the object; the giver's arm enters from the border) as before.
    """
    if mode not in MODES:
        raise ConfigError(f"depth quality mode {mode!r}: accepted {', '.join(MODES)}")
    if mode == "off":
        return None
    q = depth_quality(depth_m, intrinsics, thetas_deg, config)
    if mode == "auto" and (q.plane is None or not q.accepted):
        return None
    return q
