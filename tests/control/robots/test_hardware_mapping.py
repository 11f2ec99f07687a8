"""The Franka and UR drivers without hardware: what can be checked honestly here.

- Connecting to a loopback address where nothing listens (127.0.0.9, never a real network address)
  fails quickly with one RobotConnectionError line naming the address.
- Every abstract method of Robot is implemented, and every vendor name the drivers call exists in
  the installed library (checked by introspection, and the lists are checked against the source).
- The pure parts: the Panda kinematic model against Franka's published geometry, the tool-to-base
  gain rotation, UR pose vectors, step limits and the force-mode spring.

Nothing here moves a robot or stands in for one: the motion commands are untested without hardware.
"""
import inspect
import re
import time
from pathlib import Path

import numpy as np
import pytest

from handoverkit.control.robots import franka as franka_module
from handoverkit.control.robots import ur as ur_module
from handoverkit.control.robots.base import ImpedanceGains, Robot
from handoverkit.control.robots.config import connect, parse_robot_file
from handoverkit.control.robots.franka import FRANKY_API, FrankaRobot, PandaKinematics, tool_to_base_gains
from handoverkit.control.robots.ur import (
    UR_RTDE_API,
    URRobot,
    limit_tool_step,
    pose_from_ur,
    spring_wrench,
    ur_from_pose,
)
from handoverkit.core.errors import ConfigError, RobotConnectionError
from handoverkit.core.geometry import Pose, euler_xyz_to_quat, rotation_angle_rad

LOOPBACK = "127.0.0.9"  # loopback only: nothing listens there, so the connection is refused at once


def _config(backend: str, kind: str = "parallel_jaw"):
    return parse_robot_file(f"""
backend = "{backend}"
address = "{LOOPBACK}"
[effector]
name = "hand"
kind = "{kind}"
max_aperture_m = 0.08
[task]
goal_position_m = [0.4, 0.3, 0.3]
goal_radius_m = 0.05
""", "robot.toml")


# ---- connecting to nothing -------------------------------------------------------------------------
@pytest.mark.parametrize("backend, module, vendor", [("franka", "franky", "Franka"), ("ur", "rtde_control", "UR")])
def test_an_unreachable_robot_is_one_line_naming_its_address_quickly(backend, module, vendor, capfd):
    pytest.importorskip(module)
    start = time.monotonic()
    with pytest.raises(RobotConnectionError) as exc:
        connect(_config(backend))
    assert time.monotonic() - start < 5.0
    message = str(exc.value)
    assert message.startswith(f"cannot reach the {vendor} at {LOOPBACK}: ") and "\n" not in message
    assert len(message) > len(f"cannot reach the {vendor} at {LOOPBACK}: ")  # the library's reason follows
    assert capfd.readouterr().err == ""  # ur_rtde's own "connect: Connection refused" print is kept off stderr


def test_the_franka_driver_refuses_a_hand_it_cannot_drive_before_connecting():
    with pytest.raises(ConfigError, match=r"robot.toml: effector.kind: the Franka driver drives a Franka Hand"):
        FrankaRobot(_config("franka", kind="soft"))


# ---- completeness -----------------------------------------------------------------------------------
@pytest.mark.parametrize("cls", [FrankaRobot, URRobot])
def test_every_abstract_method_of_robot_is_implemented(cls):
    assert not inspect.isabstract(cls), cls.__abstractmethods__
    for name in Robot.__abstractmethods__:
        assert getattr(cls, name) is not getattr(Robot, name), name


def _names_used(source: str, receiver: str) -> set[str]:
    return set(re.findall(rf"{receiver}\.(\w+)", source))


def test_every_franky_name_the_driver_uses_exists_in_franky():
    franky = pytest.importorskip("franky")
    for owner, names in FRANKY_API.items():
        obj = franky if owner == "franky" else getattr(franky, owner)
        missing = [n for n in names if not hasattr(obj, n)]
        assert not missing, f"{owner} lacks {missing}"
    source = inspect.getsource(franka_module)
    assert _names_used(source, r"(?:self\._fr|\bfr)") <= set(FRANKY_API["franky"])
    assert _names_used(source, r"self\._robot") <= set(FRANKY_API["Robot"])
    assert _names_used(source, r"self\._gripper") <= set(FRANKY_API["Gripper"])
    assert _names_used(source, r"\bmotion") <= set(FRANKY_API["CartesianImpedanceTrackingMotion"])


def test_every_ur_rtde_name_the_driver_uses_exists_in_ur_rtde():
    rtde_control = pytest.importorskip("rtde_control")
    rtde_receive = pytest.importorskip("rtde_receive")
    classes = {"RTDEControlInterface": rtde_control.RTDEControlInterface,
               "RTDEReceiveInterface": rtde_receive.RTDEReceiveInterface}
    for owner, names in UR_RTDE_API.items():
        missing = [n for n in names if not hasattr(classes[owner], n)]
        assert not missing, f"{owner} lacks {missing}"
    source = inspect.getsource(ur_module)
    assert _names_used(source, r"self\._control") <= set(UR_RTDE_API["RTDEControlInterface"])
    assert _names_used(source, r"self\._receive") <= set(UR_RTDE_API["RTDEReceiveInterface"])


# ---- the Panda's kinematic model --------------------------------------------------------------------
def test_the_panda_model_puts_the_hand_tcp_where_libfranka_does():
    k = PandaKinematics()
    pose = k.forward(np.zeros(7))
    # Franka's kinematic parameters at q = 0: flange at (0.088, 0, 0.926), Franka Hand TCP 0.1034 below,
    # rotated -45 deg about the flange's z axis, which points down.
    assert np.allclose(pose.position_m, [0.088, 0.0, 0.8226], atol=1e-4)
    c = np.sqrt(0.5)
    assert np.allclose(pose.rotation, [[c, c, 0], [c, -c, 0], [0, 0, -1]], atol=1e-3)
    assert np.allclose(k.lower_rad, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    assert np.allclose(k.upper_rad, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])


def test_the_panda_model_follows_the_ee_frame_set_in_desk_and_solves_ik():
    F_T_EE = np.eye(4)
    F_T_EE[2, 3] = 0.2  # a longer tool, no rotation
    assert np.isclose(PandaKinematics(F_T_EE).forward(np.zeros(7)).position_m[2], 0.926 - 0.2, atol=1e-4)
    k = PandaKinematics()
    target = k.forward(k.home_rad + np.array([0.3, -0.2, 0.2, 0.3, -0.2, 0.2, 0.1]))
    solution = k.solve(target, k.home_rad)
    assert solution.converged and solution.position_error_m < 1e-3
    reached = k.forward(solution.q_rad)
    assert rotation_angle_rad(reached.rotation, target.rotation) < 1e-2


def test_tool_axis_stiffness_is_rotated_into_the_base_frame():
    gains = ImpedanceGains(stiffness=(100.0, 200.0, 300.0, 10.0, 20.0, 30.0), damping_ratio=0.5)
    K, D = tool_to_base_gains(np.eye(3), gains)
    assert np.allclose(np.diag(K), gains.stiffness) and np.allclose(np.diag(D), np.sqrt(gains.stiffness))
    Rz = Pose(position_m=(0, 0, 0), quat_wxyz=tuple(euler_xyz_to_quat(0, 0, np.pi / 2))).rotation
    K, _ = tool_to_base_gains(Rz, gains)  # tool x along base y
    assert np.allclose(np.diag(K), [200, 100, 300, 20, 10, 30])


# ---- UR pose vectors, step limits, force-mode spring ----------------------------------------------
def test_ur_pose_vectors_round_trip_with_axis_angle():
    rng = np.random.default_rng(0)
    for _ in range(50):
        pose = Pose(position_m=tuple(rng.normal(size=3)), quat_wxyz=tuple(rng.normal(size=4)))
        back = pose_from_ur(ur_from_pose(pose))
        assert np.allclose(back.matrix, pose.matrix, atol=1e-9)
    quarter = pose_from_ur([0.1, 0.2, 0.3, 0.0, 0.0, np.pi / 2])
    assert np.allclose(quarter.rotation @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(ur_from_pose(quarter)[3:], [0, 0, np.pi / 2])


def test_a_tool_step_is_limited_in_translation_and_rotation():
    current = Pose(position_m=(0.0, 0.0, 0.0))
    target = Pose(position_m=(1.0, 0.0, 0.0), quat_wxyz=tuple(euler_xyz_to_quat(0, 0, 1.0)))
    step = limit_tool_step(current, target, 0.01, 0.02)
    assert np.allclose(step.position_m, [0.01, 0, 0])
    assert np.isclose(rotation_angle_rad(np.eye(3), step.rotation), 0.02)
    near = Pose(position_m=(0.001, 0.0, 0.0))
    assert np.allclose(limit_tool_step(current, near, 0.01, 0.02).matrix, near.matrix)


def test_the_force_mode_spring_pulls_toward_the_target_in_tool_axes_and_is_capped():
    gains = ImpedanceGains(stiffness=(500.0, 500.0, 100.0, 10.0, 10.0, 10.0))
    down = Pose(position_m=(0.0, 0.0, 0.5), quat_wxyz=(0.0, 1.0, 0.0, 0.0))  # tool z points down
    above = Pose(position_m=(0.0, 0.0, 0.6), quat_wxyz=down.quat_wxyz)  # 10 cm above the target
    wrench = spring_wrench(above, down, gains, max_force_n=140.0)
    assert np.allclose(wrench, [0, 0, 10.0, 0, 0, 0])  # along tool +z (down), k_z * 0.1 m
    far = Pose(position_m=(0.0, 0.0, 2.5), quat_wxyz=down.quat_wxyz)
    assert np.isclose(np.linalg.norm(spring_wrench(far, down, gains, max_force_n=140.0)[:3]), 140.0)
    turned = down.compose(Pose(position_m=(0, 0, 0), quat_wxyz=tuple(euler_xyz_to_quat(0, 0, 0.1))))  # +0.1 rad about tool z
    torque = spring_wrench(turned, down, gains, max_force_n=140.0)[3:]
    assert np.allclose(torque, [0, 0, -1.0], atol=1e-9)  # k_rot * 0.1 rad, turning it back


def test_the_driver_modules_import_without_their_vendor_libraries():
    for module in (franka_module, ur_module):
        text = Path(module.__file__).read_text()
        top = text.split("\nclass ")[0]
        assert not re.search(r"^import (franky|rtde_control|rtde_receive)|^from (franky|rtde_\w+) import", top, re.M)


@pytest.mark.sim
def test_the_panda_model_is_the_vendored_mujoco_panda():
    """Franka's parameters in NumPy against the simulator's Panda (the driver no longer needs it)."""
    import mujoco

    from handoverkit.control.robots.panda_kinematics import FLANGE_Z_M, HAND_F_T_EE
    from handoverkit.core.geometry import matrix_to_quat
    from handoverkit.sim.arms import ARMS

    spec = ARMS.get("panda").build()
    T = np.eye(4)
    T[2, 3] = FLANGE_Z_M
    T = T @ HAND_F_T_EE
    spec.body("link7").add_site(name="tool", pos=T[:3, 3], quat=matrix_to_quat(T[:3, :3]))
    model = spec.compile()
    data = mujoco.MjData(model)
    qadr = [model.jnt_qposadr[model.joint(f"joint{i}").id] for i in range(1, 8)]
    k = PandaKinematics()
    for q in np.random.default_rng(0).uniform(k.lower_rad, k.upper_rad, size=(50, 7)):
        data.qpos[qadr] = q
        mujoco.mj_kinematics(model, data)
        pose = k.forward(q)
        assert np.allclose(pose.position_m, data.site("tool").xpos, atol=1e-9)
        assert np.allclose(pose.rotation, data.site("tool").xmat.reshape(3, 3), atol=1e-9)
