"""The configuration of the robot-to-human pipelines (r2h-rule, r2h-observation, r2h-random): every
seed value in one frozen dataclass, validated before a run starts, the spine's phases nested in it."""
from __future__ import annotations

from dataclasses import dataclass, field

from handoverkit.control.handover import SpineConfig
from handoverkit.core.errors import ConfigError

METHODS = ("rule", "observation", "random")


R2H_SPINE = SpineConfig(perception_timeout_s=3.0, transit_speed_mps=0.35, angular_speed_rps=1.2, settle_s=0.15,
                        lift_m=0.15, lift_speed_mps=0.12, confirm_timeout_s=1.5, back_out_m=0.10,
                        back_out_speed_mps=0.12)


@dataclass(frozen=True, kw_only=True)
class RobotToHumanConfig:
    camera: str = "table"
    min_object_pixels: int = 150
    max_object_range_m: float = 1.6  # points beyond this from the camera are not on the table
    robot_base_radius_m: float = 0.14  # points this near the base's vertical axis are the arm itself
    table_offset_m: float = 0.0  # the table top's height above the robot base (it stands on the table)
    crop_margin: float = 0.25  # the segmenter's crop: the object's pixel box grown by this fraction a side
    handover_height_m: float = 1.10  # world height of the handover location: a standing adult's elbow to chest
    pregrasp_m: float = 0.10  # the reach ends this far above the grasp
    approach_speed_mps: float = 0.10
    random_draws: int = 20
    ik_seeds: int = 3
    # The affordance segmenter's weights: "" is the shipped default (the pretrained-encoder net),
    # "unet" the small net trained from scratch, else a path to a .pt with its .json.
    segmenter: str = ""
    # Scoop, pound and support parts renamed by their shape in the depth crop when it is decisive
    # (perception.affordance_geometry); false keeps the network's names.
    part_shapes: bool = True
    # The shared phases with this seed's values (`--set spine.FIELD=VALUE`): the pick lifts the
    # object 15 cm off the table before presenting it.
    spine: SpineConfig = field(default_factory=lambda: R2H_SPINE)

    def __post_init__(self) -> None:
        if self.segmenter not in ("", "unet"):
            from pathlib import Path

            if not (Path(self.segmenter).is_file() and Path(self.segmenter).with_suffix(".json").is_file()):
                raise ConfigError(f"segmenter {self.segmenter!r}: no such weights file with its .json beside it; "
                                  "accepted: '' (the default), 'unet', or a path to weights")
        if self.min_object_pixels < 10:
            raise ConfigError(f"min_object_pixels must be at least 10, got {self.min_object_pixels}")
        if not 0.6 <= self.handover_height_m <= 1.6:
            raise ConfigError(f"handover_height_m must be in [0.6, 1.6] m, got {self.handover_height_m}")
        for name in ("pregrasp_m", "approach_speed_mps", "max_object_range_m", "robot_base_radius_m"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not (-0.5 <= self.table_offset_m <= 0.5 and 0.0 <= self.crop_margin <= 1.0):
            raise ConfigError(f"table_offset_m must be in [-0.5, 0.5] m and crop_margin in [0, 1], got "
                              f"{self.table_offset_m}, {self.crop_margin}")
        if self.random_draws < 1 or self.ik_seeds < 1:
            raise ConfigError("random_draws and ik_seeds must be at least 1")


@dataclass(frozen=True, kw_only=True)
class RobotToHumanObservationConfig(RobotToHumanConfig):
    # A file written by `handoverkit orientation learn` (`--set orientations=FILE`); empty: the
    # shipped one. Read here, so that a missing or malformed file fails before any episode.
    orientations: str = ""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.orientations:
            from handoverkit.grasping.orientation import ObservationOrientation

            ObservationOrientation.from_file(self.orientations)


def default_config(name: str = "r2h-rule") -> RobotToHumanConfig:
    """The seed's values for r2h-rule, r2h-random or r2h-observation (which also names its orientations file)."""
    if name not in ("r2h-rule", "r2h-observation", "r2h-random"):
        raise ConfigError(f"no robot-to-human pipeline {name!r}; accepted: r2h-rule, r2h-observation, r2h-random")
    return RobotToHumanObservationConfig() if name == "r2h-observation" else RobotToHumanConfig()


__all__ = ["METHODS", "R2H_SPINE", "RobotToHumanConfig", "RobotToHumanObservationConfig", "default_config"]
