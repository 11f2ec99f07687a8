"""End-effector kinds, the state a hand reports and the commands it takes: the part of the robot
boundary that pipelines see, the same for a simulated hand and a real one.

Closure is normalised: 0 = open, 1 = fully closed (the command); a hand blocked by an object
stops short of the closure it reaches in free air, and that shortfall is what hold sensing reads.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from handoverkit.core.errors import ConfigError


class EffectorKind(str, Enum):
    PARALLEL_JAW = "parallel_jaw"
    DEXTEROUS = "dexterous"
    SOFT = "soft"


@dataclass(frozen=True, kw_only=True)
class EffectorInfo:
    """What a hand is, from its model (not from the scene): fixed for a robot's lifetime."""

    name: str
    kind: EffectorKind
    max_aperture_m: float  # widest object the hand can take
    # Soft hands: how far past the tool point, along the tool z axis, the fingers reach while
    # closing from open to closed in free air (m); 0 for hands that do not sweep below the tool.
    closing_reach_m: float = 0.0
    # Soft hands with a second, thumb-index synergy (SetPinch): where the two tips meet when it
    # closes in free air, in the tool frame (m), and how far past the tool point along the tool z
    # axis any part of the hand reaches while it closes (m). None / 0: no pinch synergy.
    pinch_point_tool_m: tuple[float, float, float] | None = None
    pinch_reach_m: float = 0.0
    # ... and the gap between the thumb and index pads at pinch closures 0, 0.1, ..., 1 (m)
    pinch_gaps_m: tuple[float, ...] = ()
    # Soft hands: the synergy closure of the hand's own grasp pre-shape (fingers partially closed,
    # the tips reaching the giver's palm first); None: the hand gives none.
    preshape_closure: float | None = None


@dataclass(frozen=True, kw_only=True)
class EffectorState:
    """What the hand reports now. `closure` is measured (0 open, 1 where the hand ends when it
    closes in free air); `command` is the closure last commanded."""

    command: float
    closure: float
    jaw_width_m: float | None = None  # parallel jaw only: the distance between the pads
    joint_positions_rad: tuple[float, ...] = ()
    joint_closures: tuple[float, ...] = ()  # dexterous / soft: per finger joint, as `closure`


@dataclass(frozen=True, kw_only=True)
class SetClosure:
    """Any hand: close to `closure` (0 open, 1 closed): the soft hand's one synergy, the jaw's
    stroke, the dexterous hand's open-to-closed posture blend."""

    closure: float

    def __post_init__(self) -> None:
        if not 0.0 <= self.closure <= 1.0:
            raise ConfigError(f"closure must be in [0, 1], got {self.closure}")


@dataclass(frozen=True, kw_only=True)
class Grip:
    """Parallel jaw: close to `width_m` between the pads, pressing with at most `force_n`."""

    width_m: float
    force_n: float

    def __post_init__(self) -> None:
        if not self.width_m >= 0.0:
            raise ConfigError(f"width_m must be at least 0, got {self.width_m}")
        if not 0.0 < self.force_n <= 70.0:
            raise ConfigError(f"force_n must be in (0, 70] N (a Franka Hand's rating), got {self.force_n}")


@dataclass(frozen=True, kw_only=True)
class SetJoints:
    """Dexterous hand: position targets for its 20 joints (rad), in the hand model's order."""

    q_rad: tuple[float, ...]

    def __post_init__(self) -> None:
        import math

        if len(self.q_rad) != 20 or not all(math.isfinite(v) for v in self.q_rad):
            raise ConfigError(f"a dexterous-hand configuration is 20 finite joint angles, got {len(self.q_rad)}")


@dataclass(frozen=True)
class SetPinch:
    """Soft hand with a pinch synergy (EffectorInfo.pinch_point_tool_m set): close thumb and index
    to `closure` (0 open, 1 tips together), the other fingers open."""

    closure: float

    def __post_init__(self) -> None:
        if not 0.0 <= self.closure <= 1.0:
            raise ConfigError(f"pinch closure must be in [0, 1], got {self.closure}")


EffectorCommand = SetClosure | Grip | SetJoints | SetPinch

__all__ = ["EffectorCommand", "EffectorInfo", "EffectorKind", "EffectorState", "Grip", "SetClosure", "SetJoints", "SetPinch"]
