"""Typed, validated configuration of a handover Gymnasium environment, checked before a world is built.

Every field has a default; `gymnasium.make(ENV_ID, **fields)` overrides any of them by name
(`env_config` turns the keyword arguments into a config and names the accepted ones on a typo).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

from handoverkit.core.errors import ConfigError

ACTION_MODES = ("twist", "joints")
# The world's work space the tool is kept in (twist actions), in the world frame (m): above the
# 0.75 m table top, within the arm's reach of the handover region. An action that would leave it
# is clamped at its walls, so that random exploration does not fold the arm into the table.
WORKSPACE_LOW_M = (-0.10, -0.60, 0.77)
WORKSPACE_HIGH_M = (0.90, 0.60, 1.60)


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise ConfigError(message)


@dataclass(frozen=True, kw_only=True)
class RewardConfig:
    """Reward on the judge's statuses (one terminal reward each) plus optional dense shaping.

    Shaping adds `shaping` x (potential after the step - potential before), a potential read from the
    simulator's truth (envs/shaping.py): it does not change which policy is best, only how soon a
    learner finds out. 0 gives the sparse, status-only reward."""

    success: float = 10.0
    object_drop: float = -2.0
    # Force on the person above the limit: the episode ends at once, with this large penalty.
    human_contact: float = -50.0
    wrong_orientation: float = -1.0  # robot to human: the receiver took it, but not as the rule demands
    timeout: float = 0.0  # a truncation: the episode did not fail, it ran out of time
    shaping: float = 1.0
    time_penalty_per_s: float = 0.0  # subtracted for every simulated second

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            _check(isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value),
                   f"reward {f.name} must be a finite number, got {value!r}")
        _check(self.human_contact < 0, f"reward human_contact must be negative (a penalty), got {self.human_contact}")
        _check(self.shaping >= 0, f"reward shaping must be at least 0 (0: sparse), got {self.shaping}")


@dataclass(frozen=True, kw_only=True)
class HandoverEnvConfig:
    """One environment: a registered scene, what the agent sees and how it acts."""

    scene: str = "pinch-banana"  # a name in handoverkit.sim.scenes.SCENES
    # The robot's cameras in the observation (names of the scene's cameras), as a pipeline reads
    # them through the Robot (noisy depth); () for proprioception only.
    cameras: tuple[str, ...] = ("wrist", "front")
    image_width_px: int = 96  # rendered width of each observed camera; the height follows its model's aspect
    depth: bool = True  # a depth image (m, 0 = no reading) beside each colour image
    camera_noise: bool = True  # the camera models' depth noise, as the pipelines see it
    action_mode: str = "twist"  # "twist": tool velocity; "joints": arm joint targets around home
    control_period_s: float = 0.05  # one env step; the physics steps at the scene's 2 ms inside it
    max_episode_s: float = 15.0  # simulated seconds before the episode is truncated (status timeout)
    max_linear_speed_mps: float = 0.25  # twist action 1.0 on a translation axis
    max_angular_speed_radps: float = 1.0  # twist action 1.0 on a rotation axis
    joint_target_range_rad: float = 1.0  # joint action 1.0: home + this, clipped to the joint limits
    max_joint_speed_radps: float = 1.0  # joint targets move toward the action this fast at most
    workspace_low_m: tuple[float, float, float] = WORKSPACE_LOW_M
    workspace_high_m: tuple[float, float, float] = WORKSPACE_HIGH_M
    render_camera: str = "overview"  # the camera `render()` shows (render_mode "rgb_array")
    render_width_px: int = 320
    reward: RewardConfig = field(default_factory=RewardConfig)

    def __post_init__(self) -> None:
        _check(isinstance(self.scene, str) and bool(self.scene), f"scene must be a registered scene name, got {self.scene!r}")
        if isinstance(self.cameras, str):  # one name given bare
            object.__setattr__(self, "cameras", (self.cameras,))
        object.__setattr__(self, "cameras", tuple(self.cameras))
        _check(all(isinstance(c, str) for c in self.cameras), f"cameras must be camera names, got {self.cameras!r}")
        _check(len(set(self.cameras)) == len(self.cameras), f"cameras must not repeat, got {self.cameras!r}")
        _check(isinstance(self.image_width_px, int) and 64 <= self.image_width_px <= 640,
               f"image_width_px must be a whole number in [64, 640], got {self.image_width_px!r}")
        _check(isinstance(self.render_width_px, int) and 64 <= self.render_width_px <= 1280,
               f"render_width_px must be a whole number in [64, 1280], got {self.render_width_px!r}")
        _check(self.action_mode in ACTION_MODES,
               f"action_mode must be one of {', '.join(ACTION_MODES)}, got {self.action_mode!r}")
        _check(_number(self.control_period_s) and 0.002 <= self.control_period_s <= 0.5,
               f"control_period_s must be in [0.002, 0.5] s, got {self.control_period_s!r}")
        _check(_number(self.max_episode_s) and self.control_period_s < self.max_episode_s <= 120,
               f"max_episode_s must be above control_period_s and at most 120 s, got {self.max_episode_s!r}")
        for name, top in (("max_linear_speed_mps", 1.0), ("max_angular_speed_radps", 4.0),
                          ("joint_target_range_rad", 3.2), ("max_joint_speed_radps", 4.0)):
            value = getattr(self, name)
            _check(_number(value) and 0 < value <= top, f"{name} must be in (0, {top}], got {value!r}")
        lo, hi = tuple(self.workspace_low_m), tuple(self.workspace_high_m)
        _check(len(lo) == 3 and len(hi) == 3 and all(_number(v) for v in lo + hi) and all(a < b for a, b in zip(lo, hi)),
               f"workspace_low_m and workspace_high_m must be 3 numbers each, low below high; got {lo!r}, {hi!r}")
        object.__setattr__(self, "workspace_low_m", lo)
        object.__setattr__(self, "workspace_high_m", hi)
        _check(isinstance(self.reward, RewardConfig), f"reward must be a RewardConfig, got {type(self.reward).__name__}")


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def env_config(base: HandoverEnvConfig, overrides: dict[str, Any]) -> HandoverEnvConfig:
    """`base` with the named fields replaced; `reward` may be a RewardConfig or a dict of its fields."""
    accepted = {f.name for f in fields(HandoverEnvConfig)}
    unknown = sorted(set(overrides) - accepted)
    if unknown:
        raise ConfigError(f"unknown environment option(s) {', '.join(unknown)}; accepted: {', '.join(sorted(accepted))}")
    changes = dict(overrides)
    reward = changes.get("reward")
    if isinstance(reward, dict):
        reward_fields = {f.name for f in fields(RewardConfig)}
        bad = sorted(set(reward) - reward_fields)
        if bad:
            raise ConfigError(f"unknown reward option(s) {', '.join(bad)}; accepted: {', '.join(sorted(reward_fields))}")
        changes["reward"] = replace(base.reward, **reward)
    return replace(base, **changes)


__all__ = ["ACTION_MODES", "HandoverEnvConfig", "RewardConfig", "env_config"]
