"""The human receiver of robot-to-human handovers: a standing adult built from primitives.

The person is static except for the taking arm, a passive 7-DoF chain (ball shoulder, hinge elbow,
ball wrist) whose hand is welded softly to a mocap body. Python moves the mocap body and the arm
follows, so no human motor control has to be simulated. Taking the object is a second weld, between
hand and object, created inactive and switched on by `Receiver.grasp`.

Person frame: origin on the floor between the feet, x forward (facing direction), y to the left,
z up. Segment proportions follow Drillis & Contini's fractions of body height; the arm's length is
derived from `reach_m` instead, so that the reach the config promises is the reach the model has.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError, SceneError
from handoverkit.core.geometry import Pose, axis_angle_to_quat

SKIN = (0.87, 0.70, 0.58, 1.0)
SHIRT = (0.22, 0.36, 0.62, 1.0)
TROUSERS = (0.18, 0.19, 0.24, 1.0)
HUMAN_HAND_SPEED_MPS = 0.5  # unhurried reaching speed of an adult
_UPPER_ARM_TILT_RAD = math.radians(30.0)  # rest pose: upper arm 30 deg forward, forearm level


@dataclass(frozen=True, kw_only=True)
class ReceiverConfig:
    """Where the person stands and how big they are. `yaw_rad=None` faces the world origin (the robot)."""

    position_m: tuple[float, float] = (1.0, 0.0)
    yaw_rad: float | None = None
    height_m: float = 1.75
    # Shoulder to palm centre, arm outstretched: Drillis & Contini's upper arm (0.186 H), forearm
    # (0.146 H) and half the hand (0.108 H / 2) make 0.386 H, 0.68 m for a 1.75 m adult.
    reach_m: float = 0.68
    hand: str = "right"

    def __post_init__(self) -> None:
        p = np.asarray(self.position_m, dtype=float)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"position_m must be two finite numbers (x, y), got {self.position_m!r}")
        object.__setattr__(self, "position_m", (float(p[0]), float(p[1])))
        if self.yaw_rad is None:
            if np.linalg.norm(p) < 1e-6:
                raise ConfigError("yaw_rad must be given when position_m is the world origin "
                                  "(the default faces the origin)")
        elif not math.isfinite(self.yaw_rad):
            raise ConfigError(f"yaw_rad must be finite or None, got {self.yaw_rad!r}")
        if not 1.2 <= self.height_m <= 2.2:
            raise ConfigError(f"height_m must be in [1.2, 2.2] m (an adult), got {self.height_m!r}")
        if not 0.3 <= self.reach_m <= 1.0:
            raise ConfigError(f"reach_m must be in [0.3, 1.0] m, got {self.reach_m!r}")
        if self.hand not in ("right", "left"):
            raise ConfigError(f"hand must be 'right' or 'left', got {self.hand!r}")

    @property
    def facing_yaw_rad(self) -> float:
        if self.yaw_rad is not None:
            return float(self.yaw_rad)
        return math.atan2(-self.position_m[1], -self.position_m[0])

    @property
    def T_world_person(self) -> Pose:
        q = axis_angle_to_quat([0, 0, 1], self.facing_yaw_rad)
        return Pose(position_m=(*self.position_m, 0.0), quat_wxyz=tuple(q))


@dataclass(frozen=True)
class _Dims:
    """Segment sizes in metres, person frame."""

    H: float
    side: float  # +1 left arm, -1 right arm
    hip_z: float
    shoulder: NDArray[np.float64]
    upper_arm: float
    forearm: float
    palm: float  # wrist to palm centre
    elbow_rel: NDArray[np.float64]  # elbow relative to shoulder in the rest pose

    @property
    def hand_rest(self) -> NDArray[np.float64]:
        return self.shoulder + self.elbow_rel + np.array([self.forearm + self.palm, 0.0, 0.0])


def _dims(config: ReceiverConfig) -> _Dims:
    H = config.height_m
    side = 1.0 if config.hand == "left" else -1.0
    # 5 % longer than reach_m so the weld is never pulled against a straight elbow at the reach limit
    arm = 1.05 * config.reach_m
    fractions = np.array([0.186, 0.146, 0.054])  # upper arm, forearm, wrist-to-palm-centre
    upper, fore, palm = arm * fractions / fractions.sum()
    tilt = _UPPER_ARM_TILT_RAD
    return _Dims(H=H, side=side, hip_z=0.53 * H, shoulder=np.array([0.0, side * 0.10 * H, 0.81 * H]),
                 upper_arm=upper, forearm=fore, palm=palm,
                 elbow_rel=np.array([upper * math.sin(tilt), 0.0, -upper * math.cos(tilt)]))


def add_receiver(spec: mujoco.MjSpec, config: ReceiverConfig, *, prefix: str = "receiver/",
                 object_body: str | None = None) -> None:
    """Add the person to `spec`. With `object_body`, also an inactive weld f"{prefix}grasp" hand->object."""
    d = _dims(config)
    H = d.H
    T = config.T_world_person
    person = spec.worldbody.add_body(name=f"{prefix}base", pos=list(T.position_m), quat=list(T.quat_wxyz))

    def solid(body, name, rgba, **kw):
        # Group 0 is where handoverkit keeps collision geoms, so the laser scanner sees the person.
        return body.add_geom(name=f"{prefix}{name}", rgba=list(rgba), group=0, **kw)

    capsule, box, sphere = mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_SPHERE
    leg_r, leg_y = 0.032 * H, 0.052 * H
    for name, y in (("leg_left", leg_y), ("leg_right", -leg_y)):
        # Bottom cap touches the floor so a scanner at shin height sees two round legs.
        solid(person, name, TROUSERS, type=capsule, size=[leg_r, 0, 0], fromto=[0, y, leg_r, 0, y, d.hip_z])
    torso_top = 0.80 * H
    solid(person, "torso", SHIRT, type=box, pos=[0, 0, (d.hip_z + torso_top) / 2],
          size=[0.057 * H, 0.09 * H, (torso_top - d.hip_z) / 2])
    head_r = 0.057 * H
    solid(person, "neck", SKIN, type=capsule, size=[0.025 * H, 0, 0],
          fromto=[0, 0, torso_top, 0, 0, H - 2 * head_r])
    solid(person, "head", SKIN, type=sphere, size=[head_r, 0, 0], pos=[0, 0, H - head_r])
    other = d.shoulder * np.array([1, -1, 1])
    solid(person, "arm_idle", SHIRT, type=capsule, size=[0.025 * H, 0, 0],  # the non-taking arm hangs
          fromto=[*other, other[0], other[1], other[2] - 0.33 * H])

    # The taking arm. Gravity compensation keeps the soft mocap weld from sagging; its geoms do not
    # collide, because contacts would fight the weld and the robot's grip during the exchange.
    arm_r = 0.025 * H
    nocollide = dict(contype=0, conaffinity=0)
    passive = dict(damping=0.5, armature=0.01)
    upper = person.add_body(name=f"{prefix}upper_arm", pos=list(d.shoulder), gravcomp=1.0)
    upper.add_joint(name=f"{prefix}shoulder", type=mujoco.mjtJoint.mjJNT_BALL, **passive)
    solid(upper, "upper_arm", SHIRT, type=capsule, size=[arm_r, 0, 0], fromto=[0, 0, 0, *d.elbow_rel], **nocollide)
    fore = upper.add_body(name=f"{prefix}forearm", pos=list(d.elbow_rel), gravcomp=1.0)
    # Positive angle about +y straightens the arm; 0 is the rest pose, elbow bent 60 deg.
    straight = math.pi / 2 - _UPPER_ARM_TILT_RAD
    fore.add_joint(name=f"{prefix}elbow", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0],
                   limited=mujoco.mjtLimited.mjLIMITED_TRUE, range=[straight - math.radians(145), straight],
                   **passive)
    solid(fore, "forearm", SKIN, type=capsule, size=[0.85 * arm_r, 0, 0], fromto=[0, 0, 0, d.forearm, 0, 0],
          **nocollide)
    # The hand body's origin is the palm centre, so the mocap target position is the palm position.
    hand = fore.add_body(name=f"{prefix}hand", pos=[d.forearm + d.palm, 0, 0], gravcomp=1.0)
    hand.add_joint(name=f"{prefix}wrist", type=mujoco.mjtJoint.mjJNT_BALL, pos=[-d.palm, 0, 0], **passive)
    solid(hand, "hand", SKIN, type=box, size=[d.palm, 0.025 * H, 0.008 * H], **nocollide)
    hand.add_site(name=f"{prefix}hand_center", size=[0.01, 0, 0], rgba=[1, 0.3, 0.3, 0.0], group=4)

    rest = T.compose(Pose(position_m=tuple(d.hand_rest)))
    target = spec.worldbody.add_body(name=f"{prefix}hand_target", mocap=True,
                                     pos=list(rest.position_m), quat=list(rest.quat_wxyz))
    target.add_site(name=f"{prefix}hand_target", size=[0.01, 0, 0], rgba=[0.3, 1, 0.3, 0.5], group=4)
    _weld(spec, f"{prefix}hand_follow", f"{prefix}hand_target", f"{prefix}hand", active=True,
          relpose=(0, 0, 0, 1, 0, 0, 0))
    if object_body is not None:
        # Relative pose is rewritten at grasp time; the zero quaternion here means "as in qpos0".
        _weld(spec, f"{prefix}grasp", f"{prefix}hand", object_body, active=False, relpose=(0,) * 7)


def _weld(spec: mujoco.MjSpec, name: str, body1: str, body2: str, *, active: bool,
          relpose: tuple[float, ...]) -> None:
    # eq data layout for welds: anchor (3), relpose pos (3) + quat (4), torquescale. The spec's own
    # default anchor is not zero, so every entry is written.
    data = np.zeros(mujoco.mjNEQDATA)
    data[3:10] = relpose
    data[10] = 1.0
    spec.add_equality(name=name, type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                      name1=body1, name2=body2, active=active, data=list(data), solref=[0.02, 1.0])


def offer_point_m(config: ReceiverConfig) -> NDArray[np.float64]:
    """World position where the person offers the hand (the rest palm centre), known before compiling."""
    T = config.T_world_person
    return T.rotation @ _dims(config).hand_rest + np.array(T.position_m)


class Receiver:
    """Runtime handle on a receiver added by `add_receiver` (same config and prefix)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, config: ReceiverConfig, *,
                 prefix: str = "receiver/") -> None:
        self.model, self.data, self.config, self.prefix = model, data, config, prefix
        self.hand_body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{prefix}hand")
        target = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{prefix}hand_target")
        self.hand_site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{prefix}hand_center")
        if min(self.hand_body_id, target, self.hand_site_id) < 0:
            raise SceneError(f"the model holds no receiver with prefix {prefix!r}; build it with add_receiver")
        self.mocap_id = int(model.body_mocapid[target])
        self.grasp_eq_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, f"{prefix}grasp")
        d = _dims(config)
        T = config.T_world_person
        self._shoulder = T.rotation @ d.shoulder + np.array(T.position_m)
        self._rest = offer_point_m(config)
        self._forward = T.rotation[:, 0]

    def shoulder_m(self) -> NDArray[np.float64]:
        return self._shoulder.copy()

    def reach_point_m(self) -> NDArray[np.float64]:
        """Where the person offers the hand: palm centre in the rest pose, forward of and below the shoulder."""
        return self._rest.copy()

    def is_within_reach(self, point_m) -> bool:
        v = np.asarray(point_m, dtype=float) - self._shoulder
        return bool(np.linalg.norm(v) <= self.config.reach_m and v @ self._forward > 0.0)

    def hand_position_m(self, data: mujoco.MjData | None = None) -> NDArray[np.float64]:
        return (self.data if data is None else data).site_xpos[self.hand_site_id].copy()

    def target_m(self, data: mujoco.MjData | None = None) -> NDArray[np.float64]:
        return (self.data if data is None else data).mocap_pos[self.mocap_id].copy()

    def set_target(self, data: mujoco.MjData, point_m) -> None:
        data.mocap_pos[self.mocap_id] = np.asarray(point_m, dtype=float)

    def update(self, data: mujoco.MjData, object_pos_m, dt: float) -> None:
        """Move the hand target one step of `dt` s toward the object, if it is within reach.

        Otherwise, and once holding, the target returns to the rest pose: the person draws the
        object in. `object_pos_m=None` means no object is seen.
        """
        goal = self._rest
        if object_pos_m is not None and not self.is_holding(data) and self.is_within_reach(object_pos_m):
            goal = np.asarray(object_pos_m, dtype=float)
        cur = data.mocap_pos[self.mocap_id]
        delta = goal - cur
        dist = float(np.linalg.norm(delta))
        step = HUMAN_HAND_SPEED_MPS * max(dt, 0.0)
        if dist > step:
            delta *= step / dist
        data.mocap_pos[self.mocap_id] = cur + delta

    def grasp(self, model: mujoco.MjModel, data: mujoco.MjData, object_body_name: str) -> None:
        """Weld the object to the hand where it is now (no jump): the person has taken it."""
        if self.grasp_eq_id < 0:
            raise SceneError(f"no grasp weld {self.prefix}grasp; pass object_body to add_receiver")
        obj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, object_body_name)
        if obj < 0 or int(model.eq_obj2id[self.grasp_eq_id]) != obj:
            bound = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.eq_obj2id[self.grasp_eq_id]))
            raise SceneError(f"the receiver can grasp only {bound!r} (set in add_receiver), not {object_body_name!r}")
        h = self.hand_body_id
        R_h = data.xmat[h].reshape(3, 3)
        rel_pos = R_h.T @ (data.xpos[obj] - data.xpos[h])
        rel_quat = np.zeros(4)
        neg = np.zeros(4)
        mujoco.mju_negQuat(neg, data.xquat[h])
        mujoco.mju_mulQuat(rel_quat, neg, data.xquat[obj])
        model.eq_data[self.grasp_eq_id, 3:6] = rel_pos
        model.eq_data[self.grasp_eq_id, 6:10] = rel_quat
        data.eq_active[self.grasp_eq_id] = 1

    def release(self, data: mujoco.MjData) -> None:
        if self.grasp_eq_id >= 0:
            data.eq_active[self.grasp_eq_id] = 0

    def is_holding(self, data: mujoco.MjData | None = None) -> bool:
        d = self.data if data is None else data
        return self.grasp_eq_id >= 0 and bool(d.eq_active[self.grasp_eq_id])
