"""Compose a MuJoCo handover world from registered parts: arm, end-effector, giver, object, cameras."""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.core.errors import HandoverkitError, SceneError
from handoverkit.core.geometry import axis_angle_to_quat, matrix_to_quat
from handoverkit.sim.arms import ARMS, ArmModel
from handoverkit.sim.camera_models import CAMERA_MODELS, CameraModel
from handoverkit.sim.config import CameraMount, SceneConfig
from handoverkit.sim.effectors import EFFECTORS, EffectorModel
from handoverkit.sim.giver import GiverPlacement, place_giver, posture_vector
from handoverkit.sim.giver_hand import build_giver_hand
from handoverkit.sim.objects import OBJECTS, ObjectModel, add_object_body

TABLE_TOP_M = 0.75
ROBOT_BASE_M = (0.0, 0.0, TABLE_TOP_M)
START_CLOSURE = 0.3  # fraction of the hold posture the giver's fingers start at, before closing


def look_at_quat(position: NDArray, target: NDArray, up: NDArray) -> NDArray:
    """MuJoCo camera orientation (looks along its -z, y up) that looks from position to target."""
    f = np.asarray(target, float) - np.asarray(position, float)
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    if np.linalg.norm(r) < 1e-6:
        r = np.cross(f, [1.0, 0.0, 0.0]) if abs(f[0]) < 0.9 else np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    return matrix_to_quat(np.column_stack([r, u, -f]))


@dataclass(frozen=True, kw_only=True)
class CameraHandle:
    mount: CameraMount
    model: CameraModel
    intrinsics: CameraIntrinsics  # at the rendered resolution
    mj_name: str


@dataclass(frozen=True, kw_only=True)
class BuiltScene:
    config: SceneConfig
    model: mujoco.MjModel
    arm: ArmModel
    effector: EffectorModel
    obj: ObjectModel
    placement: GiverPlacement | None
    cameras: tuple[CameraHandle, ...]
    home_qpos: NDArray[np.float64]  # the arm at home, the giver's hand starting to close on the object


def _add_environment(spec: mujoco.MjSpec) -> None:
    spec.option.timestep = 0.002
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.noslip_iterations = 3
    spec.visual.global_.offwidth = 1920
    spec.visual.global_.offheight = 1440
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                     rgb1=[0.75, 0.8, 0.85], rgb2=[0.35, 0.4, 0.45], width=256, height=256)
    spec.add_texture(name="floor", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=[0.45, 0.45, 0.47], rgb2=[0.38, 0.38, 0.4], width=256, height=256)
    # All ten texture slots: MuJoCo 4.0 corrupts memory when a short list is attached to another spec.
    spec.add_material(name="floor", textures=["", "floor"] + [""] * 8, texrepeat=[8, 8])
    # A textured table top gives domain randomisation a surface to repaint (sim/randomize.py).
    spec.add_texture(name="table", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT,
                     rgb1=[0.55, 0.42, 0.3], rgb2=[0.5, 0.38, 0.27], mark=mujoco.mjtMark.mjMARK_RANDOM,
                     random=0.05, markrgb=[0.5, 0.38, 0.27], width=128, height=128)
    spec.add_material(name="table", textures=["", "table"] + [""] * 8, texrepeat=[2, 2])
    world = spec.worldbody
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[4, 4, 0.05], material="floor")
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.3, 0.45, TABLE_TOP_M / 2],
                   pos=[0.1, 0, TABLE_TOP_M / 2], material="table")
    world.add_light(name="key", pos=[0.3, -0.6, 2.6], dir=[0, 0.25, -1], diffuse=[0.7, 0.7, 0.7], castshadow=False)
    world.add_light(name="fill", pos=[-0.6, 0.8, 2.2], dir=[0.3, -0.3, -1], diffuse=[0.35, 0.35, 0.35], castshadow=False)


def _add_robot(spec: mujoco.MjSpec, arm: ArmModel, effector: EffectorModel) -> None:
    frame = spec.worldbody.add_frame(pos=list(ROBOT_BASE_M))
    spec.attach(arm.build(), prefix="arm/", frame=frame)
    flange = spec.body(f"arm/{arm.flange_body}")
    if flange is None:
        raise SceneError(f"arm {arm.name} has no flange body {arm.flange_body!r}")
    mount = flange.add_site(name="ee_mount", size=[0.01, 0, 0], group=5)
    spec.attach(effector.build(), prefix="ee/", site=mount)
    # Wrist force/torque sensor between the flange and the end-effector: MuJoCo measures the
    # force that a site's body receives from its parent, so the site sits on the effector's root.
    root = spec.body("ee/base")
    if root is None:
        raise SceneError(f"end-effector {effector.name} has no root body 'base' to carry the wrist sensor")
    root.add_site(name="ft_sensor", size=[0.005, 0, 0], group=5)
    spec.add_sensor(name="wrist_force", type=mujoco.mjtSensor.mjSENS_FORCE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname="ft_sensor")
    spec.add_sensor(name="wrist_torque", type=mujoco.mjtSensor.mjSENS_TORQUE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname="ft_sensor")


def _add_giver(spec: mujoco.MjSpec, placement: GiverPlacement, hold_weld: bool) -> None:
    frame = spec.worldbody.add_frame()
    spec.attach(build_giver_hand(), prefix="giver/", frame=frame)
    root = spec.body("giver/root")
    root.pos = list(placement.root_position_m)
    root.quat = list(placement.root_quat_wxyz)
    if hold_weld:
        # The giver's grip is a soft weld between palm and object, active until the release
        # rule fires: holding a free object with servoed fingers alone is not stable in MuJoCo.
        spec.add_equality(name="giver_grip", type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                          name1="giver/palm", name2="object", solref=[0.02, 1], data=[0] * 10 + [1, 0])


def _add_camera(spec: mujoco.MjSpec, mount: CameraMount) -> CameraHandle:
    cam_model = CAMERA_MODELS.get(mount.model).scaled(mount.width_px)
    intr = cam_model.intrinsics
    if mount.mount == "scene":
        parent, up = spec.worldbody, np.array([0.0, 0.0, 1.0])
    else:
        parent, up = spec.body("ee/base"), np.array([1.0, 0.0, 0.0])
    quat = look_at_quat(np.array(mount.position_m), np.array(mount.look_at_m), up)
    name = f"cam_{mount.name}"
    parent.add_camera(name=name, pos=list(mount.position_m), quat=list(quat), fovy=intr.fovy_deg)
    return CameraHandle(mount=mount, model=cam_model, intrinsics=intr, mj_name=name)


def build_scene(config: SceneConfig) -> BuiltScene:
    """Compile the scene; raises SceneError for impossible combinations or poses."""
    arm, effector, obj = ARMS.get(config.arm), EFFECTORS.get(config.effector), OBJECTS.get(config.object)
    spec = mujoco.MjSpec()
    spec.modelname = f"{config.arm}_{config.effector}_{config.object}"
    spec.compiler.degree = False  # every angle in handoverkit is in radians
    _add_environment(spec)
    spec.option.timestep = config.timestep_s
    _add_robot(spec, arm, effector)
    placement = None
    if config.giver is not None:
        placement = place_giver(config.giver, obj.bounds_m, obj.grip_point_m)
        add_object_body(spec.worldbody, obj, name="object", pos_m=tuple(placement.object_position_m),
                        quat_wxyz=tuple(placement.object_quat_wxyz))
        _add_giver(spec, placement, hold_weld=config.giver.hold.value != "open-palm")
    else:
        # Robot-to-human: the object lies on the table beside the robot, long side across the table.
        x, y = config.table_object_xy_m
        add_object_body(spec.worldbody, obj, name="object", pos_m=(x, y, TABLE_TOP_M + obj.bottom_offset_m),
                        quat_wxyz=tuple(axis_angle_to_quat([0.0, 0.0, 1.0], config.table_object_yaw_rad)))
    if config.receiver is not None:
        from handoverkit.sim.receiver import add_receiver

        add_receiver(spec, config.receiver, object_body="object")
    if config.room is not None:
        from handoverkit.sim.rooms import add_room

        add_room(spec, config.room)
    cameras = tuple(_add_camera(spec, m) for m in config.cameras)
    _set_collision_classes(spec)
    try:
        model = spec.compile()
    except ValueError as exc:  # MuJoCo reports compile errors as ValueError
        raise SceneError(f"scene {spec.modelname} does not compile: {exc}") from None
    built = BuiltScene(config=config, model=model, arm=arm, effector=effector, obj=obj,
                       placement=placement, cameras=cameras, home_qpos=_home_qpos(model, arm, config))
    if config.giver is not None:
        _check_no_intersection(built)
    return built


WORLD_BIT, ROBOT_BIT, HUMAN_BIT = 1, 2, 4


def _set_collision_classes(spec: mujoco.MjSpec) -> None:
    """The robot and the humans collide with everything but themselves.

    The vendored arm meshes of non-adjacent links overlap slightly, and a robot's own links are
    kept apart by its joint limits, not by contacts; likewise a hand's phalanges.
    """
    for geom in spec.geoms:
        if geom.contype == 0 and geom.conaffinity == 0:
            continue  # visual only
        if geom.name.startswith(("arm/", "ee/")):
            geom.contype, geom.conaffinity = ROBOT_BIT, WORLD_BIT | HUMAN_BIT
        elif geom.name.startswith(("giver/", "receiver/")):
            geom.contype, geom.conaffinity = HUMAN_BIT, WORLD_BIT | ROBOT_BIT
        else:
            geom.contype, geom.conaffinity = WORLD_BIT, WORLD_BIT | ROBOT_BIT | HUMAN_BIT


def _home_qpos(model: mujoco.MjModel, arm: ArmModel, config: SceneConfig) -> NDArray[np.float64]:
    """The start configuration. (Not written into qpos0: MuJoCo measures joint angles from it.)"""
    q = model.qpos0.copy()
    joints = [j for j in range(model.njnt) if model.joint(j).name.startswith("arm/")]
    for j, v in zip(joints, arm.home_qpos_rad):
        q[model.jnt_qposadr[j]] = v
    if config.giver is not None:
        for jid, v in posture_vector(config.giver.hold, model, prefix="giver/").items():
            # The hand starts a little open and closes onto the object while the scene settles.
            q[model.jnt_qposadr[jid]] = START_CLOSURE * v
    return q


def _check_no_intersection(built: BuiltScene) -> None:
    model = built.model
    data = mujoco.MjData(model)
    data.qpos[:] = built.home_qpos
    mujoco.mj_forward(model, data)
    obj_body = model.body("object").id
    for i in range(data.ncon):
        c = data.contact[i]
        b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
        names = {model.body(b1).name, model.body(b2).name}
        if obj_body in (b1, b2) and any(n.startswith(("giver/", "arm/", "ee/")) for n in names) and c.dist < -0.006:
            other = (names - {"object"}).pop()
            raise SceneError(
                f"object {built.obj.name!r} intersects {other} by {-c.dist * 100:.1f} cm at the start; "
                "choose another hold, a smaller object or another offer point")


__all__ = ["BuiltScene", "CameraHandle", "build_scene", "look_at_quat", "HandoverkitError"]
