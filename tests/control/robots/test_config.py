"""The robot file: a valid file becomes typed, frozen config; every malformed one is one line
naming the file and the field."""
import dataclasses
import importlib.util

import numpy as np
import pytest

from handoverkit.control.robots.config import ROBOT_BACKENDS, connect, load_robot_file, parse_robot_file
from handoverkit.control.robots.robot_file import RobotFileCameras
from handoverkit.core.effector import EffectorKind
from handoverkit.core.errors import ConfigError, SensorError, UnknownNameError

VALID = """\
backend = "franka"
address = "127.0.0.9"
control_period_s = 0.02

[effector]
name = "franka-hand"
kind = "parallel_jaw"
max_aperture_m = 0.08

[[cameras]]
name = "front"
serial = "123456789012"
width = 848
height = 480
fps = 15
[cameras.T_base_camera]
position_m = [1.2, 0.0, 0.6]
quat_wxyz = [0.5, -0.5, -0.5, 0.5]

[[cameras]]
name = "wrist"
serial = "210987654321"
[cameras.T_base_camera]
position_m = [0.0, 0.0, 1.0]
quat_wxyz = [1, 0, 0, 0]

[limits]
contact_force_limit_n = 120.0
max_speed_mps = 0.3

[task]
goal_position_m = [0.4, 0.3, 0.3]
goal_radius_m = 0.05
"""


def _variant(old: str, new: str) -> str:
    assert old in VALID, old  # a variant of text that is not there would test nothing
    return VALID.replace(old, new, 1)


def test_a_valid_file_is_parsed_into_typed_frozen_config(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(VALID)
    c = load_robot_file(path)
    assert (c.source, c.backend, c.address, c.control_period_s) == (str(path), "franka", "127.0.0.9", 0.02)
    assert c.effector.kind is EffectorKind.PARALLEL_JAW and c.effector.info().max_aperture_m == 0.08
    front, wrist = c.cameras
    assert (front.name, front.serial, front.width, front.height, front.fps) == ("front", "123456789012", 848, 480, 15)
    assert (wrist.width, wrist.height, wrist.fps) == (640, 480, 30)  # defaults
    assert np.allclose(front.T_base_camera.rotation[:, 2], [-1, 0, 0])  # optical axis looks back along -x
    task = c.handover_task
    assert task.goal_position_m == (0.4, 0.3, 0.3) and task.contact_force_limit_n == 120.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.address = "127.0.0.1"  # type: ignore[misc]


def test_optional_tables_take_their_defaults():
    text = VALID.split("[[cameras]]")[0] + "[task]\ngoal_position_m = [0, 0, 0.5]\ngoal_radius_m = 0.1\n"
    c = parse_robot_file(text.replace("control_period_s = 0.02\n", ""))
    assert c.cameras == () and c.control_period_s == 0.01
    assert c.limits.contact_force_limit_n == 140.0  # ISO/TS 15066, hand


MALFORMED = [
    (_variant('backend = "franka"\n', ""), "backend: missing"),
    (_variant('"franka"', '"kuka"'), "backend: unknown value 'kuka'; accepted: franka, ur, sim"),
    (_variant('"127.0.0.9"', '"robot.local"'), "address: expected an IPv4 or IPv6 address"),
    (_variant('"127.0.0.9"', "12"), "address: expected a string, got 12"),
    (_variant("control_period_s = 0.02", "control_period_s = 0"), "control_period_s: expected a number in (0, 0.1]"),
    (_variant("control_period_s = 0.02", 'adress = "127.0.0.9"'), "adress: unknown key; accepted here: backend"),
    (_variant("[effector]", "[hand]"), "effector: missing"),
    (_variant('name = "franka-hand"', 'name = ""'), "effector.name: expected a non-empty string"),
    (_variant('"parallel_jaw"', '"gripper"'), "effector.kind: unknown value 'gripper'; accepted: parallel_jaw"),
    (_variant("max_aperture_m = 0.08", "max_aperture_m = -0.1"), "effector.max_aperture_m: expected a number in (0, 0.5]"),
    (_variant("max_aperture_m = 0.08", "max_aperture_m = nan"), "effector.max_aperture_m: expected a finite number, got nan"),
    (_variant('serial = "123456789012"', "serial = 12"), "cameras[0].serial: expected a string, got 12"),
    (_variant('serial = "210987654321"', 'serail = "210987654321"'), "cameras[1].serial: missing"),
    (_variant("fps = 15", "fps = 15\nexposure = 3"), "cameras[0].exposure: unknown key"),
    (_variant("fps = 15", "fps = 15.5"), "cameras[0].fps: expected a whole number in [1, 300], got 15.5"),
    (_variant('name = "wrist"', 'name = "front"'), "cameras[1].name: camera name 'front' is used twice"),
    (_variant("position_m = [1.2, 0.0, 0.6]", "position_m = [1.2, 0.0]"),
     "cameras[0].T_base_camera.position_m: expected a list of 3 numbers"),
    (_variant("quat_wxyz = [1, 0, 0, 0]", "quat_wxyz = [1, 1, 0, 0]"),
     "cameras[1].T_base_camera.quat_wxyz: expected a unit quaternion (w, x, y, z), got norm 1.4142"),
    (_variant("quat_wxyz = [1, 0, 0, 0]", 'quat_wxyz = [1, 0, 0, "0"]'),
     "cameras[1].T_base_camera.quat_wxyz: expected a list of 4 numbers"),
    (_variant("[cameras.T_base_camera]\nposition_m = [1.2", "[cameras.extrinsics]\nposition_m = [1.2"),
     "cameras[0].T_base_camera: missing"),
    (_variant("contact_force_limit_n = 120.0", "contact_force_limit_n = 200.0"),
     "limits.contact_force_limit_n: expected a number in (0, 140]"),
    (_variant("max_speed_mps = 0.3", "max_speed_mps = true"), "limits.max_speed_mps: expected a number, got True"),
    (_variant("max_speed_mps = 0.3", "max_speed = 0.3"), "limits.max_speed: unknown key"),
    (_variant("goal_position_m = [0.4, 0.3, 0.3]", "goal_position_m = [0.4, 0.3, inf]"),
     "task.goal_position_m: expected 3 finite numbers"),
    (_variant("goal_radius_m = 0.05\n", ""), "task.goal_radius_m: missing"),
    (_variant("[task]", "[target]"), "task: missing"),
    (_variant("[effector]", 'effector = "franka-hand"\n[hand]'), "effector: expected a table, got 'franka-hand'"),
    (VALID.replace("[[cameras]]", "[cameras]", 1), "not valid TOML"),
    ('backend = "franka"\naddress = ', "not valid TOML"),
]


@pytest.mark.parametrize("text, expected", MALFORMED, ids=[e.split(":")[0] for _, e in MALFORMED])
def test_each_malformed_file_gets_one_line_naming_the_file_and_field(tmp_path, text, expected):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_robot_file(path)
    message = str(exc.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    assert expected in message, message


def _unreadable(tmp_path, kind):
    if kind == "missing":
        return tmp_path / "missing.toml"
    if kind == "folder":
        return tmp_path
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'backend = "\xe9"\n')
    return path


@pytest.mark.parametrize("kind, expected", [
    ("missing", "no such file; write one with `handoverkit robot template"),
    ("folder", "is a folder, not a robot file"),
    ("latin1", "not valid TOML: not UTF-8 text"),
])
def test_unreadable_files_get_one_line(tmp_path, kind, expected):
    path = _unreadable(tmp_path, kind)
    with pytest.raises(ConfigError) as exc:
        load_robot_file(path)
    message = str(exc.value)
    assert message.startswith(f"{path}: ") and expected in message and "\n" not in message


def test_the_backends_are_a_registry_and_sim_is_not_connected_from_a_file():
    assert ROBOT_BACKENDS.names() == ["franka", "ur", "sim"]
    with pytest.raises(ConfigError, match=r"robot.toml: backend: a 'sim' robot is built from a scene"):
        connect(parse_robot_file(VALID.replace('"franka"', '"sim"'), "robot.toml"))


def test_cameras_open_only_when_asked_for():
    cameras = RobotFileCameras(parse_robot_file(VALID).cameras)  # no device, no pyrealsense2 needed
    assert cameras.names() == ("front", "wrist")
    with pytest.raises(UnknownNameError, match="unknown camera 'side'; accepted: front, wrist"):
        cameras.get("side")
    if importlib.util.find_spec("pyrealsense2") is None:
        with pytest.raises(SensorError, match="needs pyrealsense2"):
            cameras.get("front")
    cameras.close()
    cameras.close()  # safe twice
