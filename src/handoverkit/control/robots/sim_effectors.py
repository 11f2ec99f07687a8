"""End-effector commands for the three simulated hands: what SimRobot executes for a hand command.

- Parallel jaw: a width and a grip force, as a real gripper's `grasp(width, force)` takes them
  (the Franka Hand: 8 cm stroke, up to 70 N).
- Dexterous hand: a 20-joint configuration target, or a closing motion from an initial to a
  final joint state (what the dexterous seed's network predicts per grasp type) in which each
  finger stops where it meets the object and then squeezes a little further.
- Soft hand: one synergy value from open (0) to closed (1), the tendon pull of the Pisa/IIT
  SoftHand's single motor; the fingers adapt to the object by themselves.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.sim.effectors.base import EffectorKind
from handoverkit.sim.effectors.dexterous import PREFIXES
from handoverkit.sim.world import SimWorld

SQUEEZE_RAD = 0.1  # past first contact, so the finger presses the object instead of resting on it


def _require(world: SimWorld, kind: EffectorKind) -> None:
    have = world.scene.effector.kind
    if have is not kind:
        raise ConfigError(f"this command is for a {kind.value} effector; the scene has {world.scene.effector.name}")


def grip(world: SimWorld, width_m: float, force_n: float) -> None:
    """Parallel jaw: close (or open) to `width_m` between the pads, pressing with at most `force_n`."""
    _require(world, EffectorKind.PARALLEL_JAW)
    e = world.scene.effector
    if not 0.0 <= width_m <= e.max_aperture_m:
        raise ConfigError(f"width_m must be in [0, {e.max_aperture_m:.3f}] m, got {width_m}")
    if not 0.0 < force_n <= 70.0:
        raise ConfigError(f"force_n must be in (0, 70] N (the gripper's rating), got {force_n}")
    a = int(world.ee_actuators[0])
    world.data.ctrl[a] = (e.max_aperture_m - width_m) / 2  # the actuator drives one finger's travel
    # The two coupled fingers share the grip: each pushes with half of it.
    world.model.actuator_forcerange[a] = (-force_n / 2, force_n / 2)


def jaw_width_m(world: SimWorld) -> float:
    _require(world, EffectorKind.PARALLEL_JAW)
    a = int(world.ee_actuators[0])
    j = world.model.actuator_trnid[a, 0]
    return float(world.scene.effector.max_aperture_m - 2 * world.data.qpos[world.model.jnt_qposadr[j]])


def set_synergy(world: SimWorld, closure: float) -> None:
    """Soft hand: 0 open, 1 fully closed (full tendon pull)."""
    _require(world, EffectorKind.SOFT)
    if not 0.0 <= closure <= 1.0:
        raise ConfigError(f"synergy closure must be in [0, 1], got {closure}")
    world.set_effector(closure)


def set_hand_configuration(world: SimWorld, q_rad: NDArray[np.float64]) -> None:
    """Dexterous hand: position targets for the 20 joints, in the order of `joint_names()`."""
    _require(world, EffectorKind.DEXTEROUS)
    q = np.asarray(q_rad, float)
    if q.shape != (20,) or not np.all(np.isfinite(q)):
        raise ConfigError(f"a dexterous-hand configuration is 20 finite joint angles, got shape {q.shape}")
    lo, hi = world.model.actuator_ctrlrange[world.ee_actuators].T
    world.data.ctrl[world.ee_actuators] = np.clip(q, lo, hi)


@dataclass
class ClosingMotion:
    """Dexterous hand: interpolate from `q_initial` to `q_final` over `duration_s`; a finger that
    touches the object stops there (plus SQUEEZE_RAD towards its final state)."""

    q_initial: NDArray[np.float64]
    q_final: NDArray[np.float64]
    duration_s: float
    t0_s: float

    def __post_init__(self) -> None:
        self.q_initial, self.q_final = np.asarray(self.q_initial, float), np.asarray(self.q_final, float)
        if self.q_initial.shape != (20,) or self.q_final.shape != (20,):
            raise ConfigError("q_initial and q_final must both hold 20 joint angles")
        if self.duration_s <= 0:
            raise ConfigError(f"duration_s must be positive, got {self.duration_s}")
        self.stopped_at: dict[str, NDArray[np.float64]] = {}

    def step(self, world: SimWorld) -> bool:
        """Send this step's targets; True once every finger has stopped or the motion is over."""
        s = float(np.clip((world.time_s - self.t0_s) / self.duration_s, 0.0, 1.0))
        q = self.q_initial + s * (self.q_final - self.q_initial)
        touching = _fingers_touching(world)
        for k, finger in enumerate(PREFIXES):
            sl = slice(4 * k, 4 * k + 4)
            if finger in touching and finger not in self.stopped_at:
                direction = np.sign(self.q_final[sl] - self.q_initial[sl])
                self.stopped_at[finger] = q[sl] + SQUEEZE_RAD * direction
            if finger in self.stopped_at:
                q[sl] = self.stopped_at[finger]
        set_hand_configuration(world, q)
        return s >= 1.0 or len(self.stopped_at) == len(PREFIXES)


def _fingers_touching(world: SimWorld) -> set[str]:
    m, d = world.model, world.data
    out = set()
    for i in range(d.ncon):
        c = d.contact[i]
        for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
            if b in world.object_geoms:
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, a) or ""
                for finger in PREFIXES:
                    if name.startswith(f"ee/{finger}_"):
                        out.add(finger)
    return out
