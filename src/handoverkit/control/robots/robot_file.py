"""What a robot file says, as frozen dataclasses, and its cameras opened lazily.

config.py parses and validates the file into these and connects the backend named in it; the
drivers (franka.py, ur.py) take a `RobotFileConfig`. Keeping the types here, apart from the parser
and the backend registry, lets the drivers import them while config.py imports the drivers.
`RobotFileCameras` opens the file's RealSense cameras lazily, on first use, so a robot can be
checked with no camera attached.
"""
from __future__ import annotations

from dataclasses import dataclass

from handoverkit.control.robots.base import HandoverTask
from handoverkit.core.effector import EffectorInfo, EffectorKind
from handoverkit.core.errors import UnknownNameError
from handoverkit.core.geometry import Pose
from handoverkit.sensors.bag_stream import BagTopics
from handoverkit.sensors.base import CameraSource

# ISO/TS 15066 Annex A: the permissible quasi-static contact force on the hand and fingers.
ISO_TS_15066_HAND_FORCE_N = 140.0


@dataclass(frozen=True, kw_only=True)
class EffectorConfig:
    name: str
    kind: EffectorKind
    max_aperture_m: float

    def info(self) -> EffectorInfo:
        return EffectorInfo(name=self.name, kind=self.kind, max_aperture_m=self.max_aperture_m)


@dataclass(frozen=True, kw_only=True)
class CameraConfig:
    """A RealSense camera and its hand-eye calibration: the camera's optical frame in the arm's base."""

    name: str
    serial: str
    T_base_camera: Pose
    width: int = 640
    height: int = 480
    fps: int = 30
    # In the robot's ROS bags (`handoverkit replay BAG`): the colour, camera-info and registered
    # depth topics; None: the camera is not in bags (info None: `camera_info` beside the colour).
    topic: str | None = None
    info_topic: str | None = None
    depth_topic: str | None = None


@dataclass(frozen=True, kw_only=True)
class LimitsConfig:
    contact_force_limit_n: float = ISO_TS_15066_HAND_FORCE_N
    max_speed_mps: float = 0.25  # ISO 10218-1 reduced speed: a safe default for a first run


@dataclass(frozen=True, kw_only=True)
class TaskConfig:
    goal_position_m: tuple[float, float, float]
    goal_radius_m: float


@dataclass(frozen=True, kw_only=True)
class RobotFileConfig:
    source: str  # the file it was read from, for error messages
    backend: str
    address: str
    effector: EffectorConfig
    task: TaskConfig
    cameras: tuple[CameraConfig, ...] = ()
    limits: LimitsConfig = LimitsConfig()
    control_period_s: float = 0.01
    bag: BagTopics | None = None  # the [bag] table with the cameras' topics: which topics of a bag are which sensor

    @property
    def handover_task(self) -> HandoverTask:
        return HandoverTask(goal_position_m=self.task.goal_position_m, goal_radius_m=self.task.goal_radius_m,
                            contact_force_limit_n=self.limits.contact_force_limit_n)


class RobotFileCameras:
    """The file's cameras as RealSense sources, each opened the first time it is asked for.

    Opening lazily lets `robot check` and arm-only tests run with no camera (or no pyrealsense2)
    present; a missing library or device is then reported by `get` as a SensorError."""

    def __init__(self, cameras: tuple[CameraConfig, ...]) -> None:
        self._configs = {c.name: c for c in cameras}
        self._open: dict[str, CameraSource] = {}

    def names(self) -> tuple[str, ...]:
        return tuple(self._configs)

    def get(self, name: str) -> CameraSource:
        if name not in self._configs:
            raise UnknownNameError("camera", name, self._configs)
        if name not in self._open:
            from handoverkit.sensors.realsense import RealSenseSource

            c = self._configs[name]
            self._open[name] = RealSenseSource(width_px=c.width, height_px=c.height, fps=c.fps, serial=c.serial,
                                               T_world_camera=c.T_base_camera, name=c.name)
        return self._open[name]

    def close(self) -> None:
        while self._open:
            self._open.popitem()[1].close()


__all__ = ["ISO_TS_15066_HAND_FORCE_N", "CameraConfig", "EffectorConfig", "LimitsConfig", "RobotFileCameras",
           "RobotFileConfig", "TaskConfig"]
