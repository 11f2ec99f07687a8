"""The object's oriented box with one side on the hand plane, and the stable-box trigger
(the soft-handover seed, 004, III-A3).

The seed expresses the object points in the hand plane and along its normal, then takes Open3D's
oriented box (the PCA of the convex hull). Open3D's box cannot be told to keep an axis, so the
default method, "plane-pca", does the PCA in the plane itself: a 2D convex hull of the in-plane
coordinates, the principal axes of its vertices, and the extent along the normal. "open3d" runs
Open3D's `OrientedBoundingBox.create_from_points` on the points extruded along the normal (each
point at the lowest and the highest normal coordinate), which makes the normal a principal axis of
the hull, and checks that Open3D returned it as one (PerceptionError otherwise).

Box axes (columns of `R_frame_box`) and `extent_m` are ordered: x = the major in-plane axis
(sign: toward the hand frame's +x), y = the minor in-plane axis, z = the hand-plane normal.

`complete_hidden_side=True` is an addition to the seed. One camera sees only the object's near
surface, so the box of the visible points is too thin along the view and its centre sits too
close to the camera (by about a radius for a ball). Completion assumes the object is about as
deep as it is wide: the box's extent along the hand normal grows to its minor in-plane extent,
on the side away from the camera, but never through the hand plane when the object lies on the
camera's side of it (the hidden part cannot be inside the palm).
"""
from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from handoverkit.core.errors import ConfigError, PerceptionError, TooFewPointsError
from handoverkit.core.geometry import Pose
from handoverkit.core.observations import OrientedBox, PointCloud

MIN_BOX_POINTS = 10


def _hull_vertices_2d(xy: NDArray) -> NDArray[np.float64]:
    try:
        return xy[ConvexHull(xy).vertices]
    except QhullError:
        raise TooFewPointsError("the object points are degenerate in the hand plane (collinear or coincident); "
                                "no box can be fitted") from None


def _axes_plane_pca(local: NDArray) -> NDArray[np.float64]:
    """In-plane 2x2 axes (columns: major, minor) from the PCA of the 2D convex hull's vertices."""
    hull = _hull_vertices_2d(local[:, :2])
    w, v = np.linalg.eigh(np.cov((hull - hull.mean(axis=0)).T))
    return v[:, ::-1]


def _axes_open3d(local: NDArray) -> NDArray[np.float64]:
    import open3d as o3d

    z = local[:, 2]
    prism = np.concatenate([np.column_stack([local[:, :2], np.full(len(local), z.min())]),
                            np.column_stack([local[:, :2], np.full(len(local), z.max() + 1e-6)])])
    try:
        obb = o3d.geometry.OrientedBoundingBox.create_from_points(o3d.utility.Vector3dVector(prism))
    except RuntimeError as exc:
        raise TooFewPointsError(f"Open3D could not fit a box to the object points: {exc}") from None
    R = np.asarray(obb.R)
    k = int(np.argmax(np.abs(R[2])))
    if abs(R[2, k]) < 1 - 1e-3:
        raise PerceptionError("Open3D's box has no axis along the hand normal (near-equal principal "
                              "extents); use method='plane-pca'")
    inplane = np.delete(R, k, axis=1)[:2]
    ext = np.ptp(local[:, :2] @ inplane, axis=0)
    return inplane[:, np.argsort(-ext)]


BOX_METHODS: dict[str, Callable[[NDArray], NDArray]] = {"plane-pca": _axes_plane_pca, "open3d": _axes_open3d}


def box_on_hand_plane(cloud: PointCloud, T_frame_hand: Pose, *, method: str = "plane-pca",
                      min_points: int = MIN_BOX_POINTS, complete_hidden_side: bool = False,
                      viewpoint_m: NDArray | None = None) -> OrientedBox:
    """The oriented box of `cloud` with its z along the hand normal (see the module docstring).

    `T_frame_hand` is the hand frame in the cloud's frame (e.g. `HandObservation.T_camera_hand` for
    a camera-frame cloud). The box is returned in the cloud's frame. `viewpoint_m`: where the
    camera is in the cloud's frame, for `complete_hidden_side` (default: the frame's origin, which
    is the camera for a camera-frame cloud).
    """
    if method not in BOX_METHODS:
        raise ConfigError(f"unknown box method {method!r}; accepted: {', '.join(BOX_METHODS)}")
    if len(cloud) < min_points:
        raise TooFewPointsError(f"the object cloud has {len(cloud)} points; a box needs at least {min_points}")
    R_h, t_h = T_frame_hand.rotation, np.asarray(T_frame_hand.position_m)
    local = (cloud.points_m - t_h) @ R_h  # hand frame: x, y in the plane, z along the normal
    axes2 = BOX_METHODS[method](local)
    if axes2[:, 0] @ [1.0, 0.0] < 0:
        axes2[:, 0] *= -1
    axes2[:, 1] = [-axes2[1, 0], axes2[0, 0]]  # right-handed with the normal
    R_hand_box = np.eye(3)
    R_hand_box[:2, :2] = axes2
    box_coords = local @ R_hand_box
    lo, hi = box_coords.min(axis=0), box_coords.max(axis=0)
    if complete_hidden_side:
        lo, hi = _complete_along_normal(lo, hi, R_h, t_h, viewpoint_m)
    center_hand = R_hand_box @ ((lo + hi) / 2)
    return OrientedBox(center_m=R_h @ center_hand + t_h, R_frame_box=R_h @ R_hand_box, extent_m=hi - lo,
                       frame=cloud.frame)


def _complete_along_normal(lo: NDArray, hi: NDArray, R_h: NDArray, t_h: NDArray,
                           viewpoint_m: NDArray | None) -> tuple[NDArray, NDArray]:
    """Box bounds (hand/box coordinates, z = normal) deepened away from the viewpoint (see the
    module docstring)."""
    eye = np.zeros(3) if viewpoint_m is None else np.asarray(viewpoint_m, float).reshape(3)
    eye_z = float((eye - t_h) @ R_h[:, 2])  # the viewpoint's height over the hand plane
    missing = max(0.0, float(hi[1] - lo[1]) - float(hi[2] - lo[2]))
    lo, hi = lo.copy(), hi.copy()
    if eye_z >= hi[2]:  # camera above the box: the hidden side is below it
        if lo[2] >= 0.0:  # the whole object on the camera's side of the hand: stop at the plane
            missing = min(missing, float(lo[2]))
        lo[2] -= missing
    elif eye_z <= lo[2]:
        if hi[2] <= 0.0:
            missing = min(missing, -float(hi[2]))
        hi[2] += missing
    return lo, hi


@dataclass(frozen=True, kw_only=True)
class StabilityConfig:
    """The box is stable once `window` consecutive boxes agree: every centre within
    `max_position_change_m` of the window's mean centre and the volume spread (max - min) at most
    `max_volume_change` of the window's median volume. Defaults: 10 frames (a third of a second at
    30 Hz), 1 cm (about the depth noise of a consumer RGB-D camera at 1 m), 20 % (a box on a
    few hundred noisy points varies by about 10 %). The seed gives no numbers ("no sudden changes").

    `median_of` > 1 judges the running median of the last `median_of` boxes (centre per axis and
    volume) instead of each raw box: single noisy frames (a Kinect v1 box on a small object jumps
    by 30-50 % in volume from frame to frame) no longer restart the count, while a real change
    (the object moved or was swapped) still moves the median and keeps the box unstable.

    `max_extent_change_m` > 0 also accepts a window whose volume spread is larger, if no side of
    the box spreads by more than that: a marker 1.5 cm thick whose height reads 9 or 12 mm changes
    its volume by a third while the box is as steady as a depth camera can make it.
    `missing_frames`: frames in a row without a box that do not restart the window (a thin object
    gives too few points on some frames); they add nothing to it either."""

    window: int = 10
    max_position_change_m: float = 0.01
    max_volume_change: float = 0.2
    median_of: int = 1
    max_extent_change_m: float = 0.0
    missing_frames: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.window, int) and self.window >= 2):
            raise ConfigError(f"window must be an integer >= 2, got {self.window!r}")
        if not self.max_position_change_m > 0:
            raise ConfigError(f"max_position_change_m must be positive, got {self.max_position_change_m}")
        if not self.max_volume_change > 0:
            raise ConfigError(f"max_volume_change must be positive, got {self.max_volume_change}")
        if not (isinstance(self.median_of, int) and self.median_of >= 1):
            raise ConfigError(f"median_of must be an integer >= 1, got {self.median_of!r}")
        if not 0.0 <= self.max_extent_change_m <= 0.1:
            raise ConfigError(f"max_extent_change_m must be in [0, 0.1] m, got {self.max_extent_change_m}")
        if not (isinstance(self.missing_frames, int) and 0 <= self.missing_frames <= 100):
            raise ConfigError(f"missing_frames must be an integer in [0, 100], got {self.missing_frames!r}")


class BoxStabilityMonitor:
    """Feed one box per frame; `update` says whether the box is stable (the handover may start)."""

    def __init__(self, config: StabilityConfig = StabilityConfig()) -> None:
        self.config = config
        self._centers: deque[NDArray] = deque(maxlen=config.window)
        self._volumes: deque[float] = deque(maxlen=config.window)
        self._extents: deque[NDArray] = deque(maxlen=config.window)
        self._raw: deque[OrientedBox] = deque(maxlen=config.median_of)
        self._frame: str | None = None
        self._missing = 0

    def reset(self) -> None:
        self._centers.clear()
        self._volumes.clear()
        self._extents.clear()
        self._raw.clear()
        self._frame = None
        self._missing = 0

    def update(self, box: OrientedBox | None) -> bool:
        """Add this frame's box; `None` (no box this frame) restarts the window, unless it is one
        of at most `missing_frames` in a row."""
        if box is None:
            self._missing += 1
            if self._missing > self.config.missing_frames:
                self.reset()
            return False
        self._missing = 0
        if self._frame is not None and box.frame != self._frame:
            raise ConfigError(f"boxes must stay in one frame, got {box.frame!r} after {self._frame!r}")
        self._frame = box.frame
        self._raw.append(box)
        if len(self._raw) < self.config.median_of:
            return False
        self._centers.append(np.median([b.center_m for b in self._raw], axis=0))
        self._volumes.append(float(np.median([b.volume_m3 for b in self._raw])))
        self._extents.append(np.median([b.extent_m for b in self._raw], axis=0))
        return self.is_stable

    @property
    def smoothed_box(self) -> OrientedBox | None:
        """The latest box's axes with the median centre and extents of the last `median_of` boxes
        (fewer until that many came), or None since the last reset: what the monitor judges."""
        if not self._raw:
            return None
        last = self._raw[-1]
        return OrientedBox(center_m=np.median([b.center_m for b in self._raw], axis=0), R_frame_box=last.R_frame_box,
                           extent_m=np.median([b.extent_m for b in self._raw], axis=0), frame=last.frame)

    @property
    def is_stable(self) -> bool:
        c = self.config
        if len(self._centers) < c.window:
            return False
        centers = np.array(self._centers)
        drift = float(np.max(np.linalg.norm(centers - centers.mean(axis=0), axis=1)))
        vol = np.array(self._volumes)
        med = float(np.median(vol))
        spread = float(vol.max() - vol.min()) / med if med > 0 else np.inf
        ext = np.array(self._extents)
        steady_sides = c.max_extent_change_m > 0 and float((ext.max(axis=0) - ext.min(axis=0)).max()) <= c.max_extent_change_m
        return drift <= c.max_position_change_m and (spread <= c.max_volume_change or steady_sides)


__all__ = ["BOX_METHODS", "BoxStabilityMonitor", "MIN_BOX_POINTS", "StabilityConfig", "box_on_hand_plane"]
