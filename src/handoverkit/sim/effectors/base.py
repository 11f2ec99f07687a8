"""What every end-effector model provides, so that scenes mount and drive them the same way."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco

from handoverkit.core.effector import EffectorKind
from handoverkit.core.registry import Registry


@dataclass(frozen=True, kw_only=True)
class EffectorModel:
    """A mountable end-effector.

    `build()` returns a fresh MjSpec whose worldbody has one body named "base" (mounted on the
    arm's flange, its z axis along the flange's z axis) holding a site named "tcp": the tool centre
    point, z axis pointing out of the hand along the approach direction. Actuators keep their
    order; once mounted every name gets the scene's prefix (e.g. "ee/").
    """

    name: str
    kind: EffectorKind
    build: Callable[[], mujoco.MjSpec]
    ctrl_open: tuple[float, ...]  # one value per actuator, in actuator order
    ctrl_close: tuple[float, ...]
    contact_geoms: tuple[str, ...]  # unprefixed geom names that form the grasping surfaces
    max_aperture_m: float  # widest object the hand can take
    mass_kg: float
    # Soft hands: the synergy closure of the soft-handover seed's "partially closed" grasp
    # pre-shape, fingertips reaching the giver's palm first (its own for each hand's springs).
    preshape_closure: float | None = None


EFFECTORS: Registry[EffectorModel] = Registry("end-effector")
