"""The robot file: one TOML file that says which real arm to drive and how its cell is laid out.

A pipeline runs on a real robot only through a robot file, so everything site-specific lives
here (the arm's address, its hand, the hand-eye calibration of each camera, the force limit, the
task) and nothing of it in code. The file is parsed into frozen, validated dataclasses; a
malformed file raises `ConfigError` with one line that names the file, the field path and what
is accepted (`robot.toml: cameras[0].serial: expected a string, got 12`), because the person
reading it is standing next to a robot and should not have to read a traceback.

`ROBOT_BACKENDS` maps a backend name to `connect(config) -> Robot`; the vendor drivers are
imported only when their backend is connected, so loading a file needs no vendor library. The
parsed dataclasses and `RobotFileCameras` live in robot_file.py, which the drivers import: they
are what a driver is given, and this module imports the drivers.
"""
from __future__ import annotations

import ipaddress
import math
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any, cast

from handoverkit.control.robots.base import Robot
from handoverkit.control.robots.robot_file import (
    ISO_TS_15066_HAND_FORCE_N,
    CameraConfig,
    EffectorConfig,
    LimitsConfig,
    RobotFileCameras,
    RobotFileConfig,
    TaskConfig,
)
from handoverkit.core.effector import EffectorKind
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose, QuatWXYZ, Vec3
from handoverkit.core.registry import Registry
from handoverkit.sensors.bag_stream import BagCamera, BagTopics

_MISSING = object()


# ---- the backends --------------------------------------------------------------------------------
ROBOT_BACKENDS: Registry[Callable[[RobotFileConfig], Robot]] = Registry("robot backend")


@ROBOT_BACKENDS.register("franka")
def _connect_franka(config: RobotFileConfig) -> Robot:
    from handoverkit.control.robots.franka import FrankaRobot

    return FrankaRobot(config)


@ROBOT_BACKENDS.register("ur")
def _connect_ur(config: RobotFileConfig) -> Robot:
    from handoverkit.control.robots.ur import URRobot

    return URRobot(config)


@ROBOT_BACKENDS.register("sim")
def _connect_sim(config: RobotFileConfig) -> Robot:
    raise ConfigError(f"{config.source}: backend: a 'sim' robot is built from a scene "
                      "(`handoverkit episode SCENE`), not connected from a robot file; use franka or ur here")


def connect(config: RobotFileConfig) -> Robot:
    """Connect the robot the file describes (RobotConnectionError when it cannot be reached)."""
    return ROBOT_BACKENDS.get(config.backend)(config)


# ---- parsing -------------------------------------------------------------------------------------
def _show(value: Any) -> str:
    return repr(value) if isinstance(value, str) else str(value).replace("\n", " ")


class _Table:
    """One TOML table being read: every value taken is checked, and leftover keys are errors."""

    _taken: list[str]

    def __init__(self, source: str, path: str, data: Any) -> None:
        self.source, self.path = source, path
        if not isinstance(data, dict):
            raise self.error(f"expected a table, got {_show(data)}", path)
        self.data, self._taken = data, []

    def field(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, message: str, field: str | None = None) -> ConfigError:
        return ConfigError(f"{self.source}: {field if field is not None else self.path}: {message}")

    def take(self, key: str, default: Any = _MISSING) -> Any:
        self._taken.append(key)
        if key in self.data:
            return self.data[key]
        if default is _MISSING:
            raise self.error("missing; this field is required", self.field(key))
        return default

    def number(self, key: str, default: Any = _MISSING, *, low: float, high: float, low_open: bool = False) -> float:
        value = self.take(key, default)
        field = self.field(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"expected a number, got {_show(value)}", field)
        if not math.isfinite(value):
            raise self.error(f"expected a finite number, got {value}", field)
        if (value <= low if low_open else value < low) or value > high:
            raise self.error(f"expected a number in {'(' if low_open else '['}{low:g}, {high:g}], got {value}", field)
        return float(value)

    def integer(self, key: str, default: int, *, low: int, high: int) -> int:
        value = self.take(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise self.error(f"expected a whole number in [{low}, {high}], got {_show(value)}", self.field(key))
        return value

    def string(self, key: str, default: Any = _MISSING, *, choices: tuple[str, ...] = ()) -> str:
        value = self.take(key, default)
        field = self.field(key)
        if not isinstance(value, str):
            raise self.error(f"expected a string, got {_show(value)}", field)
        if not value.strip():
            raise self.error("expected a non-empty string", field)
        if choices and value not in choices:
            raise self.error(f"unknown value {value!r}; accepted: {', '.join(choices)}", field)
        return value

    def optional_string(self, key: str) -> str | None:
        """A string, or None where the key is left out (TOML has no null)."""
        if key not in self.data:
            self._taken.append(key)  # still listed as accepted when another key is unknown
            return None
        return self.string(key)

    def vector(self, key: str, n: int) -> tuple[float, ...]:
        value = self.take(key)
        field = self.field(key)
        if (not isinstance(value, list) or len(value) != n
                or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)):
            raise self.error(f"expected a list of {n} numbers, got {_show(value)}", field)
        if not all(math.isfinite(v) for v in value):
            raise self.error(f"expected {n} finite numbers, got {_show(value)}", field)
        return tuple(float(v) for v in value)

    def table(self, key: str, default: Any = _MISSING) -> _Table:
        return _Table(self.source, self.field(key), self.take(key, default))

    def done(self) -> None:
        extra = [k for k in self.data if k not in self._taken]
        if extra:
            raise self.error(f"unknown key; accepted here: {', '.join(self._taken)}", self.field(extra[0]))


def _pose(t: _Table) -> Pose:
    position = t.vector("position_m", 3)
    quat = t.vector("quat_wxyz", 4)
    norm = math.sqrt(sum(v * v for v in quat))
    if abs(norm - 1.0) > 1e-3:
        raise t.error(f"expected a unit quaternion (w, x, y, z), got norm {norm:.4f}", t.field("quat_wxyz"))
    t.done()
    return Pose(position_m=cast(Vec3, position), quat_wxyz=cast(QuatWXYZ, quat))  # vector() checked the lengths


def _effector(t: _Table) -> EffectorConfig:
    config = EffectorConfig(name=t.string("name"),
                            kind=EffectorKind(t.string("kind", choices=tuple(k.value for k in EffectorKind))),
                            max_aperture_m=t.number("max_aperture_m", low=0.0, high=0.5, low_open=True))
    t.done()
    return config


def _cameras(root: _Table) -> tuple[CameraConfig, ...]:
    entries = root.take("cameras", [])
    if not isinstance(entries, list):
        raise root.error(f"expected an array of tables ([[cameras]]), got {_show(entries)}", "cameras")
    cameras: list[CameraConfig] = []
    for i, entry in enumerate(entries):
        t = _Table(root.source, f"cameras[{i}]", entry)
        topic = t.optional_string("topic")  # a camera only in bags needs no serial
        camera = CameraConfig(name=t.string("name"), serial=t.string("serial") if topic is None else
                              t.optional_string("serial") or "", T_base_camera=_pose(t.table("T_base_camera")),
                              width=t.integer("width", 640, low=1, high=4096),
                              height=t.integer("height", 480, low=1, high=4096),
                              fps=t.integer("fps", 30, low=1, high=300), topic=topic,
                              info_topic=t.optional_string("info_topic"), depth_topic=t.optional_string("depth_topic"))
        t.done()
        if camera.name in {c.name for c in cameras}:
            raise t.error(f"camera name {camera.name!r} is used twice; names must be unique", t.field("name"))
        cameras.append(camera)
    return tuple(cameras)


def _address(root: _Table) -> str:
    address = root.string("address")
    try:
        return str(ipaddress.ip_address(address))
    except ValueError:
        raise root.error(f"expected an IPv4 or IPv6 address such as '172.16.0.2', got {address!r}", "address") from None


def parse_robot_file(text: str, source: str = "robot.toml") -> RobotFileConfig:
    """Parse a robot file's text; `source` names it in error messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {str(exc).splitlines()[0]}") from None
    root = _Table(source, "", data)
    backend = root.string("backend", choices=tuple(ROBOT_BACKENDS.names()))
    address = _address(root)
    effector = _effector(root.table("effector"))
    cameras = _cameras(root)
    lt = root.table("limits", {})
    limits = LimitsConfig(contact_force_limit_n=lt.number("contact_force_limit_n", ISO_TS_15066_HAND_FORCE_N,
                                                          low=0.0, high=ISO_TS_15066_HAND_FORCE_N, low_open=True),
                          max_speed_mps=lt.number("max_speed_mps", 0.25, low=0.0, high=1.5, low_open=True))
    lt.done()
    tt = root.table("task")
    task = TaskConfig(goal_position_m=tt.vector("goal_position_m", 3),  # type: ignore[arg-type]
                      goal_radius_m=tt.number("goal_radius_m", low=0.0, high=1.0, low_open=True))
    tt.done()
    period = root.number("control_period_s", 0.01, low=0.0, high=0.1, low_open=True)
    bag = _bag(root, cameras)
    root.done()
    return RobotFileConfig(source=source, backend=backend, address=address, effector=effector, task=task,
                           cameras=cameras, limits=limits, control_period_s=period, bag=bag)


def _bag(root: _Table, cameras: tuple[CameraConfig, ...]) -> BagTopics | None:
    """The [bag] table and the cameras' topics; None when the file names no topic."""
    has_table = "bag" in root.data
    t = root.table("bag", {})
    in_bags = tuple(BagCamera(name=c.name, topic=c.topic, info_topic=c.info_topic, depth_topic=c.depth_topic,
                              T_base_camera=c.T_base_camera) for c in cameras if c.topic is not None)
    names = t.take("joint_names", [])
    if not (isinstance(names, list) and all(isinstance(n, str) and n for n in names)):
        raise t.error(f"expected a list of joint names (strings), got {_show(names)}", t.field("joint_names"))
    tf = t.take("tf", False)
    if not isinstance(tf, bool):
        raise t.error(f"expected true or false, got {_show(tf)}", t.field("tf"))
    fields = {key: t.optional_string(key) for key in ("joint_states", "wrench", "laser", "base_frame", "tool_frame")}
    t.done()
    if not has_table and not in_bags:
        return None
    if not in_bags:
        raise root.error("[bag] needs at least one [[cameras]] table with a topic (its colour image topic)", "cameras")
    try:
        return BagTopics(cameras=in_bags, joint_names=tuple(names), tf=tf, **fields)
    except ConfigError as exc:
        raise root.error(str(exc), "bag") from None


def load_robot_file(path: str | Path) -> RobotFileConfig:
    """Read and validate a robot file; every problem is a one-line ConfigError naming the file."""
    source = str(path)
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{source}: no such file; write one with `handoverkit robot template > {source}`") from None
    except IsADirectoryError:
        raise ConfigError(f"{source}: is a folder, not a robot file") from None
    except OSError as exc:
        raise ConfigError(f"{source}: cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: not UTF-8 text (byte {exc.start})") from None
    return parse_robot_file(text, source)


__all__ = ["CameraConfig", "EffectorConfig", "LimitsConfig", "ROBOT_BACKENDS", "RobotFileCameras", "RobotFileConfig",
           "TaskConfig", "connect", "load_robot_file", "parse_robot_file"]
