"""Named scenes: presets composed from the part registries (arms, end-effectors, objects, holds).

Any preset can be recomposed with other parts by name (`compose`), so every sensible combination
of arm, end-effector, object and hold is one command away.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Any

from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.giver_motion import GiverMotion
from handoverkit.core.registry import Registry
from handoverkit.sim.arms import ARMS
from handoverkit.sim.config import (
    DEFAULT_CAMERAS,
    CameraMount,
    GiverConfig,
    HoldType,
    MotionConfig,
    MotionKind,
    Presentation,
    SceneConfig,
)
from handoverkit.sim.effectors import EFFECTORS
from handoverkit.sim.objects import OBJECTS
from handoverkit.sim.receiver import ReceiverConfig

SCENES: Registry[SceneConfig] = Registry("scene")
# The soft-handover seed's setup: one Kinect v1 looking down at the upturned palm from above, on
# the robot's side of the hand (0.7 m from the palm, 60 degrees below the horizontal).
PALM_KINECT = CameraMount(name="palm-kinect", model="kinect-v1", position_m=(0.30, -0.30, 1.55), look_at_m=(0.55, 0.0, 0.93))
SCENES.add("pinch-banana", SceneConfig(object="banana", giver=GiverConfig(hold=HoldType.PINCH)))
SCENES.add("multi-finger-marker", SceneConfig(object="marker", giver=GiverConfig(hold=HoldType.MULTI_FINGER)))
SCENES.add("open-palm-golf-ball", SceneConfig(effector="soft-hand", object="golf-ball", cameras=DEFAULT_CAMERAS + (PALM_KINECT,),
                                              giver=GiverConfig(hold=HoldType.OPEN_PALM, object_position_m=(0.55, 0.0, 0.95))))
# The main job's scene (`handoverkit demo`): the same set-up with a tennis ball, which the soft
# strategy takes far more often than the golf ball above (soft-1: docs/soft_handover.md).
SCENES.add("open-palm-tennis-ball", replace(SCENES.get("open-palm-golf-ball"), object="tennis-ball"))
SCENES.add("dexterous-tennis-ball", SceneConfig(effector="dexterous-hand", object="tennis-ball",
                                                giver=GiverConfig(hold=HoldType.MULTI_FINGER)))
SCENES.add("side-box", SceneConfig(object="side-box-flat", giver=GiverConfig(hold=HoldType.OPEN_PALM,
                                                                        object_position_m=(0.55, 0.0, 0.95))))
SCENES.add("lateral-pinch-marker", SceneConfig(object="marker", giver=GiverConfig(
    hold=HoldType.PINCH, presentation=Presentation.LATERAL, object_position_m=(0.45, 0.25, 1.0))))
SCENES.add("drifting-giver", SceneConfig(object="yellow-lego", giver=GiverConfig(
    hold=HoldType.PINCH, motion=MotionConfig(kind=MotionKind.DRIFT, speed_mps=0.01))))
SCENES.add("moving-giver", SceneConfig(object="foam-brick", giver=GiverConfig(
    hold=HoldType.MULTI_FINGER, motion=MotionConfig(kind=MotionKind.TRAJECTORY, amplitude_m=0.03))))
SCENES.add("ur5e-pinch-box", SceneConfig(arm="ur5e", object="box", giver=GiverConfig(hold=HoldType.PINCH)))
SCENES.add("iiwa7-multi-finger-orange", SceneConfig(arm="iiwa7", object="orange",
                                                    giver=GiverConfig(hold=HoldType.MULTI_FINGER)))
# Robot-to-human: a RealSense D435 above the table's robot half sees the object lying there.
TABLE_CAMERA = CameraMount(name="table", model="realsense-d435", position_m=(0.62, -0.45, 1.35), look_at_m=(0.22, -0.12, 0.75))
R2H_CAMERAS = DEFAULT_CAMERAS + (TABLE_CAMERA,)
SCENES.add("robot-to-human-hammer", SceneConfig(object="hammer", giver=None, cameras=R2H_CAMERAS,
                                                receiver=ReceiverConfig(position_m=(0.9, 0.1))))


def with_recorded_giver(config: SceneConfig, motion: GiverMotion, name: str = "the scene") -> SceneConfig:
    """The scene with its giver following `motion` in place of its scripted motion."""
    if config.giver is None:
        raise ConfigError(f"{name} has no giver (a robot-to-human scene): a recorded giver motion applies to "
                          "human-to-robot scenes")
    return replace(config, giver=replace(config.giver, motion=MotionConfig(kind=MotionKind.RECORDED, recorded=motion)))


# The parts `with_parts` and `compose` swap by name (the giver's motion is swapped by value).
SCENE_PARTS = ("arm", "effector", "object", "hold", "presentation")


def part_names(config: SceneConfig) -> dict[str, str | None]:
    """The scene's part of each of `SCENE_PARTS` by name (a scene without a giver has no hold or
    presentation: None)."""
    g = config.giver
    return {"arm": config.arm, "effector": config.effector, "object": config.object,
            "hold": g.hold.value if g is not None else None, "presentation": g.presentation.value if g is not None else None}


def _enum_value(kind: str, enum: type[HoldType] | type[Presentation], value: str):
    try:
        return enum(value)
    except ValueError:
        raise UnknownNameError(kind, value, [e.value for e in enum]) from None


def with_parts(config: SceneConfig, *, arm: str | None = None, effector: str | None = None, object: str | None = None,
               hold: str | None = None, presentation: str | None = None, giver_motion: GiverMotion | None = None,
               name: str = "the scene") -> SceneConfig:
    """`config` with some parts swapped by name, and its giver following a recorded motion
    (`giver_motion`) if given; raises for unknown names, and for a giver's part (hold,
    presentation, motion) on a scene without a giver. `name` names the scene in messages."""
    changes: dict[str, Any] = {k: v for k, v in (("arm", arm), ("effector", effector), ("object", object)) if v is not None}
    if hold is not None or presentation is not None:
        new_hold = _enum_value("hold", HoldType, hold) if hold is not None else None
        new_presentation = _enum_value("presentation", Presentation, presentation) if presentation is not None else None
        if config.giver is None:
            raise ConfigError(f"{name} has no giver (a robot-to-human scene): a hold or a presentation applies to "
                              "human-to-robot scenes")
        changes["giver"] = replace(config.giver, hold=new_hold or config.giver.hold,
                                   presentation=new_presentation or config.giver.presentation)
    composed = replace(config, **changes)
    if giver_motion is not None:
        composed = with_recorded_giver(composed, giver_motion, name)
    # Names are checked here, before any episode starts, so a typo fails at once with the accepted names.
    ARMS.get(composed.arm), EFFECTORS.get(composed.effector), OBJECTS.get(composed.object)
    return composed


def compose(base: str, *, arm: str | None = None, effector: str | None = None, object: str | None = None,
            hold: str | None = None, presentation: str | None = None,
            giver_motion: GiverMotion | None = None) -> SceneConfig:
    """A registered scene with some parts swapped by name, and its giver following a recorded
    motion (`giver_motion`, from `giver from-video`) if given; raises for unknown names."""
    if not isinstance(base, str):  # a config's repr is pages long: name only its type
        got = ("a SceneConfig: use dataclasses.replace(config, ...) to change a config" if isinstance(base, SceneConfig)
               else f"a value of type {type(base).__name__}")
        raise ConfigError(f"compose() takes a registered scene name (see SCENES.names()); got {got}")
    return with_parts(SCENES.get(base), arm=arm, effector=effector, object=object, hold=hold, presentation=presentation,
                      giver_motion=giver_motion, name=f"scene {base!r}")


# The dexterous seed's set-up (002, Sec. VII-A, Fig. 10): a UR5e with the 20-joint hand, and two
# cameras mounted above the robot looking down at the handover region (the seed: from behind, at
# 45 degrees; here about 58 degrees): an Azure Kinect (low precision: RGB and depth for the coarse
# hand and object points) and an Ensenso N35 (high precision: the scene cloud the object points
# are taken from). Both render at
# 640 px wide here (the Ensenso's 1280 x 1024 costs four times the rendering; its intrinsics scale).
# They sit 1.1 m above the table over the robot's base: further back, the arm at its home pose hides
# the giver's hand. The lateral giver offers at the robot's left, 0.6 m from its base (the seed's
# lateral offers are "normally farther" than the frontal ones).
DEX_LOW_CAMERA = CameraMount(name="dex-low", model="azure-kinect", position_m=(-0.05, -0.08, 1.85),
                             look_at_m=(0.50, 0.10, 0.95))
DEX_HIGH_CAMERA = CameraMount(name="dex-high", model="ensenso-n35", position_m=(-0.05, 0.08, 1.85),
                              look_at_m=(0.50, 0.10, 0.95))
DEX_CAMERAS = (DEX_LOW_CAMERA, DEX_HIGH_CAMERA)
SCENES.add("dexterous-ur5e-tennis-ball", SceneConfig(arm="ur5e", effector="dexterous-hand", object="tennis-ball",
                                                     cameras=DEX_CAMERAS, giver=GiverConfig(hold=HoldType.MULTI_FINGER)))
SCENES.add("dexterous-ur5e-lateral-tennis-ball", SceneConfig(
    arm="ur5e", effector="dexterous-hand", object="tennis-ball", cameras=DEX_CAMERAS,
    giver=GiverConfig(hold=HoldType.MULTI_FINGER, presentation=Presentation.LATERAL, object_position_m=(0.45, 0.38, 1.0))))
