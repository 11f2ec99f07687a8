"""`handoverkit robot check ROBOT.toml` and `handoverkit robot template`: the first things to run
next to a real arm. `check` reads the robot file, connects and prints what the robot reports, so a
wrong address, a missing extra or a typo in the file shows up before any pipeline runs.

Exit codes: 0 connected, 2 the file (or an option) is malformed, 3 the robot cannot be reached,
1 anything else. Errors are one line on stderr, `handoverkit: error: ...`, never a traceback.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import sys
import threading

import numpy as np

from handoverkit.cli.messages import fail as _fail
from handoverkit.control.robots.base import Robot
from handoverkit.control.robots.config import RobotFileConfig, connect, load_robot_file
from handoverkit.core.errors import ConfigError, HandoverkitError, RobotConnectionError

_VENDOR = {"franka": "Franka", "ur": "UR"}

TEMPLATE = """\
# A handoverkit robot file: `handoverkit robot check THIS_FILE` connects and prints the robot's state.
# Frames: every pose is in the arm's base frame; quaternions are (w, x, y, z).

backend = "franka"          # franka (franky-control), ur (ur-rtde) or sim
address = "172.16.0.2"      # the arm's IP address: Franka's FCI address as set in Desk, or the UR's
control_period_s = 0.01     # one pipeline control period (s), in (0, 0.1]

[effector]
name = "franka-hand"
kind = "parallel_jaw"       # parallel_jaw, soft or dexterous (the franka backend drives a Franka Hand)
max_aperture_m = 0.08       # widest object the hand takes (m)

# One [[cameras]] table per RealSense camera; leave them out to drive the arm alone.
[[cameras]]
name = "front"
serial = "000000000000"     # the serial printed on the camera (a string: quote it)
width = 640                 # optional: colour and depth resolution and rate
height = 480
fps = 30
[cameras.T_base_camera]     # hand-eye calibration: the camera's optical frame in the arm's base
position_m = [1.2, 0.0, 0.6]           # 1.2 m in front of the arm, 0.6 m up,
quat_wxyz = [0.5, -0.5, -0.5, 0.5]      # looking back at it along -x (optical z), image down = -z

[limits]
contact_force_limit_n = 140.0   # force on a person never to exceed (N): ISO/TS 15066, hand; at most 140
max_speed_mps = 0.25            # tool speed limit (m/s), at most 1.5

[task]
goal_position_m = [0.4, 0.3, 0.3]   # where a taken object is brought (m)
goal_radius_m = 0.05
"""


class _ConnectTimeout(RobotConnectionError):
    """Nothing answered in time; the connecting thread is still running."""


def _connect_within(config: RobotFileConfig, timeout_s: float) -> Robot:
    """Connect in a helper thread so that an address where nothing answers (packets dropped, not
    refused) costs `timeout_s`, not the operating system's TCP timeout of minutes."""
    outcome: dict[str, object] = {}

    def run() -> None:
        try:
            outcome["robot"] = connect(config)
        except BaseException as exc:  # handed to the caller's thread as it is
            outcome["error"] = exc

    worker = threading.Thread(target=run, name="robot-connect", daemon=True)
    worker.start()
    worker.join(timeout_s)
    if worker.is_alive():
        vendor = _VENDOR.get(config.backend, config.backend)
        raise _ConnectTimeout(f"cannot reach the {vendor} at {config.address}: no answer within {timeout_s:g} s")
    if "error" in outcome:
        raise outcome["error"]  # type: ignore[misc]
    return outcome["robot"]  # type: ignore[return-value]


def _vec(values, digits: int = 3) -> str:
    return "[" + ", ".join(f"{round(v, digits) + 0.0:.{digits}f}" for v in np.asarray(values, dtype=float)) + "]"


def _report(robot: Robot, config: RobotFileConfig) -> None:
    print(f"connected: {robot.name} ({config.backend} backend, robot file {config.source})")
    print(f"joint positions (rad): {_vec(robot.joint_positions_rad())}")
    pose = robot.tool_pose()
    print(f"tool pose: position (m) {_vec(pose.position_m)}, quat wxyz {_vec(pose.quat_wxyz, 4)}")
    wrench = robot.wrist_wrench()
    print(f"wrist wrench: force (N) {_vec(wrench.force_n, 2)}, torque (N m) {_vec(wrench.torque_nm, 2)}")
    print(f"contact force (N): {robot.contact_force_n():.2f} (limit {config.limits.contact_force_limit_n:g})")
    try:
        state = robot.effector_state()
        width = "n/a" if state.jaw_width_m is None else f"{state.jaw_width_m:.4f} m"
        print(f"hand {robot.effector.name}: width {width}, closure {state.closure:.2f}")
    except HandoverkitError as exc:
        print(f"hand {robot.effector.name}: not read: {exc}")
    names = robot.camera_names()
    print(f"cameras ({len(names)}):" + ("" if names else " none in the robot file"))
    for name in names:
        try:
            frame = robot.camera(name).read()
            print(f"  {name}: found, {frame.intrinsics.width_px}x{frame.intrinsics.height_px}")
        except HandoverkitError as exc:
            print(f"  {name}: not found: {' '.join(str(exc).split())}")


def cmd_robot_check(args: argparse.Namespace) -> int:
    if not args.timeout_s > 0:
        return _fail(f"--timeout-s must be a positive number of seconds, got {args.timeout_s}", 2)
    try:
        config = load_robot_file(args.robot_file)
    except ConfigError as exc:
        return _fail(str(exc), 2)
    saved_stderr = os.dup(2)  # a driver still connecting after the timeout may hold fd 2 redirected
    try:
        robot = _connect_within(config, args.timeout_s)
    except ConfigError as exc:
        return _fail(str(exc), 2)
    except _ConnectTimeout as exc:
        with os.fdopen(os.dup(saved_stderr), "w") as err:
            return _fail(str(exc), 3, err)
    except RobotConnectionError as exc:
        return _fail(str(exc), 3)
    except HandoverkitError as exc:
        return _fail(str(exc), 3)
    except Exception as exc:  # a vendor library's own exception: still one line
        return _fail(f"connecting to {config.address} failed: {type(exc).__name__}: {exc}", 1)
    finally:
        os.close(saved_stderr)
    try:
        _report(robot, config)
    except HandoverkitError as exc:
        return _fail(f"connected to {config.address}, then: {exc}", 3)
    except Exception as exc:
        return _fail(f"connected to {config.address}, then reading its state failed: {type(exc).__name__}: {exc}", 1)
    finally:
        with contextlib.suppress(Exception):  # the state is printed; a failing disconnect adds nothing to act on
            robot.close()
    return 0


def cmd_robot_template(args: argparse.Namespace) -> int:
    sys.stdout.write(TEMPLATE)
    return 0


def add_robot_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add `robot check` and `robot template` to a command line's subcommands."""
    robot = subparsers.add_parser("robot", help="real robots: check a robot file and its connection")
    sub = robot.add_subparsers(dest="robot_cmd", required=True)
    p = sub.add_parser("check", help="load a robot file, connect, print the robot's state (exit 2: bad file, 3: unreachable)")
    p.add_argument("robot_file", metavar="ROBOT.toml", help="the robot file (see `handoverkit robot template`)")
    p.add_argument("--timeout-s", type=float, default=10.0, help="give up connecting after this long (default 10 s)")
    p.set_defaults(func=cmd_robot_check)
    p = sub.add_parser("template", help="print an annotated example robot file")
    p.set_defaults(func=cmd_robot_template)


__all__ = ["TEMPLATE", "add_robot_parser", "cmd_robot_check", "cmd_robot_template"]
