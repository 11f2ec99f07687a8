"""Typed, validated configuration of a simulated handover scene."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Vec3
from handoverkit.core.giver_motion import GiverMotion, giver_axes_world

if TYPE_CHECKING:
    from handoverkit.sim.receiver import ReceiverConfig
    from handoverkit.sim.rooms import RoomConfig


class HoldType(str, Enum):
    PINCH = "pinch"  # thumb and index fingertips
    MULTI_FINGER = "multi-finger"  # four fingers and the thumb around the object's far end
    OPEN_PALM = "open-palm"  # palm up, the object resting on it


class Presentation(str, Enum):
    FRONTAL = "frontal"  # the giver faces the robot across the table
    LATERAL = "lateral"  # the giver stands at the robot's left


class MotionKind(str, Enum):
    STILL = "still"
    DRIFT = "drift"  # slow constant drift, as a hand that does not hold quite still
    TRAJECTORY = "trajectory"  # a slow figure-eight around the presentation point
    RECORDED = "recorded"  # a person's recorded hand motion (core.giver_motion, `giver from-video`)


def _check(cond: bool | np.bool_, message: str) -> None:
    if not cond:
        raise ConfigError(message)


@dataclass(frozen=True, kw_only=True)
class MotionConfig:
    kind: MotionKind = MotionKind.STILL
    speed_mps: float = 0.01  # drift speed
    direction: Vec3 = (0.0, 1.0, 0.0)  # drift direction in the world
    amplitude_m: float = 0.03  # trajectory amplitude
    period_s: float = 6.0  # trajectory period
    recorded: GiverMotion | None = None  # the recorded motion (kind RECORDED only)

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", MotionKind(self.kind))
        _check((self.kind is MotionKind.RECORDED) == (self.recorded is not None),
               "a recorded motion needs kind 'recorded' and a GiverMotion in `recorded` (and only it has one)")
        _check(0 <= self.speed_mps <= 0.1, f"motion speed_mps must be in [0, 0.1] m/s, got {self.speed_mps}")
        _check(0 <= self.amplitude_m <= 0.1, f"motion amplitude_m must be in [0, 0.1] m, got {self.amplitude_m}")
        _check(self.period_s > 0.5, f"motion period_s must be above 0.5 s, got {self.period_s}")
        _check(np.linalg.norm(self.direction) > 0, "motion direction must not be zero")

    def offset_m(self, t_s: float, facing_rad: float = math.pi) -> np.ndarray:
        """The hand's displacement from its offer at `t_s`, in the world; a recorded motion is turned
        from the giver's frame by the heading the giver faces (`facing_rad`)."""
        if self.recorded is not None:
            return giver_axes_world(facing_rad) @ self.recorded.offset_m(t_s)
        if self.kind is MotionKind.DRIFT:
            d = np.asarray(self.direction, float)
            return d / np.linalg.norm(d) * self.speed_mps * t_s
        if self.kind is MotionKind.TRAJECTORY:
            w = 2 * np.pi * t_s / self.period_s
            return np.array([0.0, self.amplitude_m * np.sin(w), 0.5 * self.amplitude_m * np.sin(2 * w)])
        return np.zeros(3)


@dataclass(frozen=True, kw_only=True)
class GiverConfig:
    hold: HoldType = HoldType.PINCH
    presentation: Presentation = Presentation.FRONTAL
    object_position_m: Vec3 = (0.55, 0.0, 1.0)  # where the held object's centre is offered (world)
    roll_deg: float = 0.0  # rotation of the hand about the forearm axis
    pitch_deg: float = 0.0  # fingers up (+) or down (-)
    motion: MotionConfig = field(default_factory=MotionConfig)
    release_after_s: float = 0.3  # the robot must hold the object this long before the giver lets go
    # ... and, if above 0, pull on it: change the force in the giver's grip this much (N) or draw
    # the object half a centimetre through the fingers (sim.giver.GripFeel). A giver who lets go
    # when they feel the robot pull, not when it has merely closed (grasp holds; an object resting
    # on the open palm is let go of as before).
    release_pull_n: float = 0.0
    # The object turned by its extents instead of its own axes: on the open palm it lies on its
    # largest face, longest side along the fingers (a book, a box), instead of standing on its z
    # axis (a cup); in a grasp hold it is held by one end, longest side out along the fingers and
    # shortest between thumb and fingers (a box handed over by its end).
    lay_flat: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "hold", HoldType(self.hold))
        object.__setattr__(self, "presentation", Presentation(self.presentation))
        p = np.asarray(self.object_position_m, float)
        _check(p.shape == (3,) and np.all(np.isfinite(p)), f"object_position_m must be 3 numbers, got {self.object_position_m}")
        _check(0.8 <= p[2] <= 1.5, f"object_position_m z must be in [0.8, 1.5] m (above the 0.75 m table), got {p[2]:.3f}")
        _check(0.25 <= np.hypot(p[0], p[1]) <= 0.85,
               f"the object must be offered 0.25-0.85 m from the robot base horizontally, got {np.hypot(p[0], p[1]):.3f} m")
        _check(-60 <= self.roll_deg <= 60, f"roll_deg must be in [-60, 60], got {self.roll_deg}")
        _check(-45 <= self.pitch_deg <= 45, f"pitch_deg must be in [-45, 45], got {self.pitch_deg}")
        _check(0 < self.release_after_s <= 5, f"release_after_s must be in (0, 5] s, got {self.release_after_s}")
        _check(0 <= self.release_pull_n <= 50, f"release_pull_n must be in [0, 50] N, got {self.release_pull_n}")
        if self.motion.recorded is not None:
            # the recorded hand must stay where the scene can hold it: above the table, in front of the robot
            path = p + (giver_axes_world(self.facing_rad) @ np.asarray(self.motion.recorded.offsets_m).T).T
            _check(bool(np.all(path[:, 2] >= 0.8)),
                   f"the recorded giver motion takes the object {0.8 - path[:, 2].min():.2f} m below the lowest offer "
                   "height (0.8 m, above the table): offer it higher, or record less downward motion")
            reach = np.hypot(path[:, 0], path[:, 1])
            _check(bool(np.all((reach >= 0.25) & (reach <= 1.1))),
                   f"the recorded giver motion takes the object {reach.min():.2f}-{reach.max():.2f} m from the robot "
                   "base; it must stay 0.25-1.1 m (record a shorter approach, or `giver from-video --max-travel-m`)")

    @property
    def facing_rad(self) -> float:
        """The heading the giver faces: a frontal giver looks along -x at the robot, a lateral one
        (at the robot's left) along -y."""
        return math.pi if self.presentation is Presentation.FRONTAL else -math.pi / 2

    def offset_m(self, t_s: float) -> np.ndarray:
        """Where the giver's hand is at `t_s` relative to its offer, in the world."""
        return self.motion.offset_m(t_s, self.facing_rad)


@dataclass(frozen=True, kw_only=True)
class CameraMount:
    name: str
    model: str = "realsense-d435"  # a name in handoverkit.sim.camera_models.CAMERA_MODELS
    mount: str = "scene"  # "scene" (fixed in the world) or "wrist" (on the end-effector)
    position_m: Vec3 = (-0.25, 0.0, 1.45)  # world, or flange frame for "wrist"
    look_at_m: Vec3 = (0.55, 0.0, 1.0)  # world point, or a point in the flange frame for "wrist"
    width_px: int = 640  # rendered width; intrinsics scale from the camera model's native width

    def __post_init__(self) -> None:
        _check(self.mount in ("scene", "wrist"), f"camera mount must be 'scene' or 'wrist', got {self.mount!r}")
        _check(np.linalg.norm(np.subtract(self.look_at_m, self.position_m)) > 1e-3,
               f"camera {self.name!r}: look_at_m must differ from position_m")
        _check(64 <= self.width_px <= 1920, f"camera width_px must be in [64, 1920], got {self.width_px}")


DEFAULT_CAMERAS = (
    CameraMount(name="overview", model="realsense-d435", position_m=(0.95, -1.0, 1.45), look_at_m=(0.3, 0.0, 0.95)),
    CameraMount(name="front", model="realsense-d435", position_m=(-0.2, 0.45, 1.55), look_at_m=(0.55, 0.0, 1.0)),
    CameraMount(name="side", model="kinect-v1", position_m=(0.45, -0.85, 1.25), look_at_m=(0.5, 0.0, 1.0)),
    CameraMount(name="wrist", model="realsense-d435", mount="wrist", position_m=(0.06, 0.0, 0.02),
                look_at_m=(0.0, 0.0, 0.3), width_px=320),
)


@dataclass(frozen=True, kw_only=True)
class SceneConfig:
    arm: str = "panda"
    effector: str = "parallel-jaw"
    object: str = "banana"
    giver: GiverConfig | None = field(default_factory=GiverConfig)
    receiver: ReceiverConfig | None = None  # handoverkit.sim.receiver.ReceiverConfig for robot-to-human scenes
    cameras: tuple[CameraMount, ...] = DEFAULT_CAMERAS
    timestep_s: float = 0.002
    contact_force_limit_n: float = 140.0  # ISO/TS 15066 quasi-static limit for the hand and fingers
    goal_position_m: Vec3 = (0.30, -0.35, 1.05)  # where a received object is to be brought (world)
    goal_radius_m: float = 0.10
    # Robot-to-human scenes: where the object lies on the table (world x, y) and its yaw about z.
    table_object_xy_m: tuple[float, float] = (0.28, -0.22)
    table_object_yaw_rad: float = math.pi / 2
    room: RoomConfig | None = None  # handoverkit.sim.rooms.RoomConfig: clutter around the receiver (None: an empty lab)

    def __post_init__(self) -> None:
        _check(0.0005 <= self.timestep_s <= 0.005, f"timestep_s must be in [0.0005, 0.005] s, got {self.timestep_s}")
        _check(self.contact_force_limit_n > 0, "contact_force_limit_n must be positive")
        names = [c.name for c in self.cameras]
        _check(len(set(names)) == len(names), f"camera names must be unique, got {names}")
        _check(self.giver is not None or self.receiver is not None, "a scene needs a giver or a receiver")
        xy = np.asarray(self.table_object_xy_m, dtype=float)
        _check(xy.shape == (2,) and bool(np.all(np.isfinite(xy))) and -0.2 <= xy[0] <= 0.4 and -0.45 <= xy[1] <= 0.45,
               f"table_object_xy_m must be two finite numbers on the table top (x in [-0.2, 0.4] m, y in "
               f"[-0.45, 0.45] m), got {self.table_object_xy_m!r}")
        _check(math.isfinite(self.table_object_yaw_rad), f"table_object_yaw_rad must be finite, got {self.table_object_yaw_rad!r}")
        if self.room is not None:
            from handoverkit.sim.rooms import RoomConfig

            _check(isinstance(self.room, RoomConfig),
                   f"room must be a handoverkit.sim.rooms.RoomConfig or None, got {type(self.room).__name__}")
