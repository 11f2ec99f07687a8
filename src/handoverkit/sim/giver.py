"""The human giver: where the hand is, how it holds the object, how it moves and when it lets go."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.geometry import Vec3, euler_xyz_to_quat, matrix_to_quat, quat_to_matrix
from handoverkit.sim.config import GiverConfig, HoldType, Presentation
from handoverkit.sim.giver_hand import build_giver_hand

PALM_OFFSET_M = np.array([0.0, 0.0, 0.034])  # palm body origin in the root (wrist) frame
GRIP_DEPTH_M = 0.02  # at most this much of the object's far end lies inside the giver's grip
OPEN_PALM_DROP_M = 0.014  # the thumb's ball rises 1.1 cm above the palm
GRIP_FRACTION = 0.25  # and at most this fraction of its length: small objects are held by the fingertips
# A laid object in a grasp hold (a box held by its end): its face nearest the palm this far from
# the palm's mid-plane, so that the fingers, which start open, close onto it instead of inside it.
LAID_GRIP_CLEARANCE_M = 0.05

# Joint targets (radians) per hold; joints not named stay at zero. The thumb joints were solved
# (least squares over the hand's kinematics) so that the thumb tip meets the index fingertip
# (pinch) or the index and middle fingertips (multi-finger); the other fingers curl out of the way.
_CURLED = {f"{f}J{j}": v for f in ("MF", "RF", "LF") for j, v in ((2, 1.45), (1, 1.5), (0, 1.2))}
# In a pinch the other fingers rest half-curled, each a little more than the one before it, so
# that from the back of the hand they still read as separate fingers (not as a fist).
_PINCH_REST = {"MFJ2": 0.75, "MFJ1": 1.05, "MFJ0": 0.55, "RFJ2": 0.9, "RFJ1": 1.15, "RFJ0": 0.6,
               "LFJ2": 1.05, "LFJ1": 1.2, "LFJ0": 0.65, "RFJ3": -0.06, "LFJ3": -0.12}
POSTURES: dict[HoldType, dict[str, float]] = {
    HoldType.PINCH: {"FFJ2": 0.873, "FFJ1": 0.932, "FFJ0": 0.575, "THJ4": 0.698, "THJ3": 1.04, "THJ2": 0.007,
                     "THJ1": 0.083, "THJ0": 0.0, **_PINCH_REST},
    HoldType.MULTI_FINGER: {**{f"{f}J{j}": v for f in ("FF", "MF", "RF", "LF") for j, v in ((2, 0.9), (1, 1.1), (0, 0.7))},
                            "THJ4": 0.709, "THJ3": 1.047, "THJ2": 0.187, "THJ1": 0.524, "THJ0": -1.174},
    HoldType.OPEN_PALM: {f"{f}J{j}": 0.08 for f in ("FF", "MF", "RF", "LF") for j in (2, 1)},
}


@lru_cache(maxsize=1)
def _hand_model() -> mujoco.MjModel:
    return build_giver_hand().compile()


def posture_vector(hold: HoldType, model: mujoco.MjModel | None = None, prefix: str = "") -> dict[int, float]:
    m = model if model is not None else _hand_model()
    return {m.joint(prefix + name).id: v for name, v in POSTURES[hold].items()}


@lru_cache(maxsize=8)
def grip_point_palm_m(hold: HoldType) -> tuple[float, float, float]:
    """Where the held object's grip lies, in the palm frame, for the hold's posture."""
    m = _hand_model()
    d = mujoco.MjData(m)
    for jid, v in posture_vector(hold).items():
        d.qpos[m.jnt_qposadr[jid]] = v
    mujoco.mj_kinematics(m, d)
    palm = m.body("palm").id
    R, p = d.xmat[palm].reshape(3, 3), d.xpos[palm]

    def site(i: int) -> NDArray:
        return R.T @ (d.site_xpos[m.site(f"kp{i:02d}").id] - p)

    if hold is HoldType.PINCH:
        g = 0.5 * (site(4) + site(8))
    elif hold is HoldType.MULTI_FINGER:
        g = np.mean([site(4), site(8), site(12)], axis=0)
    else:
        g = np.array([0.011, -0.0111, 0.055])  # palm centre, on the palm surface
    return cast(Vec3, tuple(float(v) for v in g))


def hand_rotation(config: GiverConfig) -> NDArray[np.float64]:
    """R_world_palm. Frontal: fingers point at the robot (-x); lateral: fingers point -y."""
    if config.hold is HoldType.OPEN_PALM:  # palm normal (-y_palm) up, thumb toward +y world
        R = np.column_stack([[0, 1, 0], [0, 0, -1], [-1, 0, 0]]).astype(float)
    else:  # thumb up, palm facing -y world
        R = np.column_stack([[0, 0, 1], [0, 1, 0], [-1, 0, 0]]).astype(float)
    R = R @ _roll_about_fingers(config.roll_deg)
    R = quat_to_matrix(euler_xyz_to_quat(0.0, np.radians(config.pitch_deg), 0.0)) @ R
    if config.presentation is Presentation.LATERAL:
        R = quat_to_matrix(euler_xyz_to_quat(0.0, 0.0, np.pi / 2)) @ R
    return R


def _roll_about_fingers(roll_deg: float) -> NDArray[np.float64]:
    return quat_to_matrix(np.array([np.cos(np.radians(roll_deg) / 2), 0, 0, np.sin(np.radians(roll_deg) / 2)]))


# The open palm's object frame in the palm frame: x along the fingers, z out of the palm (up).
_ON_PALM = np.column_stack([[0, 0, 1], [-1, 0, 0], [0, -1, 0]]).astype(float)


def flat_layout(bounds_lo_m: NDArray[np.float64], bounds_hi_m: NDArray[np.float64]
                ) -> tuple[NDArray[np.float64], tuple[float, float, float], float, NDArray[np.float64]]:
    """The object turned onto its largest face: (P, extents, bottom offset, box centre) where P
    maps object coordinates to a layout frame whose x is the longest extent and z the shortest
    (a rotation), and the rest are the bounding box's in that frame."""
    lo, hi = np.asarray(bounds_lo_m, float), np.asarray(bounds_hi_m, float)
    order = np.argsort(hi - lo)[::-1]
    P = np.zeros((3, 3))
    P[np.arange(3), order] = 1.0
    if np.linalg.det(P) < 0:
        P[1] *= -1.0
    corners = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    laid = corners @ P.T
    ext = laid.max(axis=0) - laid.min(axis=0)
    return P, (float(ext[0]), float(ext[1]), float(ext[2])), float(-laid[:, 2].min()), (laid.max(axis=0) + laid.min(axis=0)) / 2


def object_in_palm(hold: HoldType, bounds_m: tuple[NDArray[np.float64], NDArray[np.float64]], lay_flat: bool = False,
                   grip_point_m: Vec3 | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pose of the object frame in the palm frame: (position, rotation matrix), from the object's
    bounding box (`bounds_m`: low and high corners in the object frame).

    Grasp holds put the object's x axis along the fingers and leave all but its far end free, so
    that a robot can take the free part, or, with `lay_flat`, hold it by one end with its longest
    side along the fingers and its shortest between thumb and fingers (a box handed over by its
    end); the open palm lays the object's z axis along the palm normal and rests it on the palm,
    or, with `lay_flat`, lays it on its largest face with its longest side along the fingers, as a
    person hands over a book or a box lying on the palm. `grip_point_m` (object frame; an
    `ObjectModel`'s own): the point the fingers close on (with `lay_flat`, the object turned by its
    extents first), or on the open palm the point over the palm's centre (its height still from
    the bounding box).
    """
    lo, hi = np.asarray(bounds_m[0], float), np.asarray(bounds_m[1], float)
    object_size_m, bottom_offset_m = hi - lo, float(-lo[2])
    g = np.array(grip_point_palm_m(hold))
    if hold is HoldType.OPEN_PALM:
        R = _ON_PALM
        shift = np.zeros(3)  # a laid object's box centre off its origin, along and across the palm
        if lay_flat:
            P, laid_size_m, bottom_offset_m, centre = flat_layout(lo, hi)
            object_size_m = np.asarray(laid_size_m)
            R, shift = _ON_PALM @ P, _ON_PALM @ np.array([centre[0], centre[1], 0.0])
        # Long objects lie from the heel of the palm out over the fingers. The object is let go
        # of just above the palm (clear of the thumb's ball) and settles onto it.
        if grip_point_m is not None:  # that point over the palm centre, the object resting on the palm
            grip = R @ np.asarray(grip_point_m, float)
            return np.array([g[0] - 0.012 - grip[0], g[1] - (bottom_offset_m + OPEN_PALM_DROP_M), g[2] - grip[2]]), R
        along = max(g[2], 0.5 * object_size_m[0] + 0.005)
        return np.array([g[0] - 0.012, g[1] - (bottom_offset_m + OPEN_PALM_DROP_M), along]) - shift, R
    R = np.column_stack([[0, 0, 1], [0, -1, 0], [1, 0, 0]]).astype(float)
    if lay_flat:
        # Held by one end: the longest side along the fingers, out past them, and the shortest
        # across the hand between thumb and fingers, so that a gripper of a few centimetres can
        # take the free end across its thin side (the parallel-jaw seed's one-side boxes).
        P, (length, middle, _), _, centre = flat_layout(lo, hi)
        R = R @ P
        if grip_point_m is not None:  # turned so, the fingers close on that point
            return g - R @ np.asarray(grip_point_m, float), R
        box_centre = np.array([g[0], -(LAID_GRIP_CLEARANCE_M + 0.5 * middle), g[2] - GRIP_DEPTH_M + 0.5 * length])
        return box_centre - R @ ((lo + hi) / 2), R
    if grip_point_m is not None:  # the fingers close on that point
        return g - R @ np.asarray(grip_point_m, float), R
    half_x = 0.5 * object_size_m[0]
    return g + np.array([0, 0, half_x - min(GRIP_DEPTH_M, GRIP_FRACTION * 2 * half_x)]), R


GRIP_FEEL_S = 0.3  # a change in the grip is felt against its average over this long (a slow drift is not)
GRIP_SLIDE_M = 0.005  # the object drawn this far through the fingers is felt as a pull, whatever its weight


class GripFeel:
    """What the giver feels of the robot pulling on the held object: the forces their hand puts on
    it (the grip's weld and the fingers' contacts, one vector) and the object's place in their
    fingers, each against its running average over `GRIP_FEEL_S`.

    Both, because the grip is a soft weld whose stiffness MuJoCo scales with the object's mass: a
    few grams drawn out of the fingers pull with a fraction of a newton, half a kilogram barely
    moves while the force climbs."""

    def __init__(self) -> None:
        self._now: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self._mean: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    def update(self, force_n: NDArray[np.float64], place_m: NDArray[np.float64], dt_s: float) -> None:
        now = (np.asarray(force_n, float), np.asarray(place_m, float))
        k = min(1.0, dt_s / GRIP_FEEL_S)
        self._mean = now if self._mean is None else (self._mean[0] + k * (now[0] - self._mean[0]),
                                                     self._mean[1] + k * (now[1] - self._mean[1]))
        self._now = now

    def tug_n(self) -> float:
        """The grip force's change against its recent average (N)."""
        return 0.0 if self._now is None or self._mean is None else float(np.linalg.norm(self._now[0] - self._mean[0]))

    def slide_m(self) -> float:
        """How far the object has moved in the fingers against its recent place (m)."""
        return 0.0 if self._now is None or self._mean is None else float(np.linalg.norm(self._now[1] - self._mean[1]))

    def pulled(self, tug_n: float) -> bool:
        return self.tug_n() >= tug_n or self.slide_m() >= GRIP_SLIDE_M


@dataclass(frozen=True, kw_only=True)
class GiverPlacement:
    """Where the giver's forearm (mocap root) and the object start, in the world."""

    root_position_m: NDArray[np.float64]
    root_quat_wxyz: NDArray[np.float64]
    object_position_m: NDArray[np.float64]
    object_quat_wxyz: NDArray[np.float64]


def place_giver(config: GiverConfig, bounds_m: tuple[NDArray[np.float64], NDArray[np.float64]],
                grip_point_m: Vec3 | None = None) -> GiverPlacement:
    """The giver and its object for an object of this bounding box (`ObjectModel.bounds_m`) and
    grip point (`ObjectModel.grip_point_m`; None: from the box, as for every built-in object)."""
    R_world_palm = hand_rotation(config)
    p_palm_obj, R_palm_obj = object_in_palm(config.hold, bounds_m, config.lay_flat, grip_point_m)
    # The requested offer point is the object's centre; the hand is placed to hold it there.
    obj_world = np.asarray(config.object_position_m, float)
    palm_world = obj_world - R_world_palm @ p_palm_obj
    root_world = palm_world - R_world_palm @ PALM_OFFSET_M
    return GiverPlacement(root_position_m=root_world, root_quat_wxyz=matrix_to_quat(R_world_palm),
                          object_position_m=obj_world, object_quat_wxyz=matrix_to_quat(R_world_palm @ R_palm_obj))
