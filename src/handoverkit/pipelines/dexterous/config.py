"""The configuration of the dexterous-ahg pipeline (pipelines/dexterous/): every seed value in one
frozen dataclass, validated before a run starts, the spine's phases and the perception's settings
nested in it."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from handoverkit.control.handover import SpineConfig
from handoverkit.control.sensing import HoldSensingConfig
from handoverkit.core.errors import ConfigError
from handoverkit.perception.hand_search import HandSearchConfig
from handoverkit.perception.segmenter import SEGMENTERS
from handoverkit.perception.skin import SkinThresholds

WEIGHTS_DIR = Path(__file__).resolve().parents[2] / "learning" / "ahg" / "weights"
GIVER_SIDES = ("auto", "frontal", "lateral")
# The giver-to-robot direction for a known position (world): frontal, the giver across the
# table at +x; lateral, at the robot's left, +y (sim/config.py Presentation).
TOWARD_ROBOT = {"frontal": (-1.0, 0.0, 0.0), "lateral": (0.0, -1.0, 0.0)}
MODULES = ("input", "points", "filter", "net")
OBJECT_CLOUDS = ("high", "low")
LOW_CAMERAS = ("dex-low", "side")
HIGH_CAMERAS = ("dex-high", "front")


@dataclass(frozen=True, kw_only=True)
class DexPerceptionSettings:
    roi_fraction: float = 0.5  # of the low camera's image width kept (the seed: half)
    cube_side_m: float = 0.5  # the seed's 50 cm cube on the high camera's cloud
    radius_m: float = 0.03  # the seed's KD-tree radius
    fps_points: int = 256  # the seed's FPS on the query clouds
    icp: bool = True  # refine the low camera's cloud onto the high one (the seed's calibration fix)
    icp_max_correspondence_m: float = 0.02
    min_object_points: int = 20  # fewer precise object points: wait for the next frame
    skin: SkinThresholds = field(default_factory=SkinThresholds)



DEX_SPINE = SpineConfig(
    perception_period_s=0.1, perception_timeout_s=6.0,
    transit_speed_mps=0.3, angular_speed_rps=1.2, settle_s=0.2, confirm_timeout_s=0.5,
    # After closing, lift this far (world up) before waiting for the release: the giver lets go
    # once the grip feels firm, which may be before the closure ends, and only a lifted object's
    # steady load tells the robot that nobody else holds it (control/sensing.py).
    lift_m=0.03, lift_speed_mps=0.05,
    release_timeout_s=5.0, let_go_wait_s=0.2, retreat="home", carry_speed_mps=0.2,
    planning_budget_s=1.0,  # the seed's 1 s for RRT-Connect
    safety_fraction=0.5,
    # A taxonomy's joint targets read as a partial closure (a pinch leaves fingers open), so
    # "closing" is any posture past a fifth of the hand's free-air closure.
    hold=HoldSensingConfig(commanded_above=0.2),
    # Tries per delivery: the seed retries (1.26-1.94 approaches per delivery in its Table II) and
    # names no limit; three fit the experiments' 30 s episodes (a try takes 8-10 s).
    max_attempts=3)


@dataclass(frozen=True, kw_only=True)
class DexterousAhgConfig:
    # AHG-Net weights: a name in learning/ahg/weights or a path to a .pt file. ahg-sim (trained on
    # simulator grasps of 90 objects) since 2026-12-23: in dex-1 it took 15 of 60 deliveries where
    # ahg-small (synthetic labels, the default before) took 7 (docs/dexterous.md).
    model: str = "ahg-sim"
    # The grasp planner: a name in grasping.dex_planners.DEX_PLANNERS (ahg: AHG-Net with `model`;
    # analytic: the model-free search of grasping/dex_analytic.py), the seed's Table V comparison.
    planner: str = "ahg"
    planner_weights: str = ""  # a non-AHG planner's weights (.pt path); "": that planner's default
    # Only these taxonomies' grasps are tried (empty: all five); the seed's AHG-Net (3-tax) ablation
    # drops palmar-pinch and large-wrap (Table IV; it retrains, this restricts the five-taxonomy net).
    taxonomies: tuple[str, ...] = ()
    # Which camera's cloud the precise object points come from: high (the seed's Ensenso) or low
    # (the seed's Azure-Kinect-only ablation, Table IV: the low camera's frame serves both roles).
    object_cloud: str = "high"
    # The cameras by name; None: the first of LOW_CAMERAS / HIGH_CAMERAS the robot has (the seed's
    # Azure-Kinect-like low-precision one for the coarse points and its Ensenso-N35-like
    # high-precision one for the scene cloud; else a generic scene's side Kinect and front D435).
    low_camera: str | None = None
    high_camera: str | None = None
    # A name in perception.segmenter.SEGMENTERS: the object box. The learned one: the model-free mask
    # takes the robot's own hand beside the giver's for the object (both near the hand's depth).
    segmenter: str = "learned"
    search_point_m: tuple[float, float, float] = (0.55, 0.0, 1.0)  # world: where offers are made (ROI centre)
    perception: DexPerceptionSettings = field(default_factory=DexPerceptionSettings)
    # The giver's hand in the low camera's stream, as the soft pipelines find it
    # (perception/hand_search.py): MediaPipe on the region of interest, then zoomed windows and the
    # mirrored crop, the last hand carried over a few missed frames. A book or a mug over the hand
    # hides it from MediaPipe on the whole crop. HandSearchConfig(window_px=(), mirror=False,
    # carry_frames=0): single images, as before 2026-12-23.
    hand_search: HandSearchConfig = field(default_factory=HandSearchConfig)
    approach_filter_deg: float = 85.0  # the seed's angle to the giver-to-robot direction
    # The giver's side for the approach filter: auto (beyond the object as seen from the robot),
    # frontal (the giver at +x: the filter axis is -x) or lateral (the giver at +y: -y).
    giver_side: str = "auto"
    # The robot hand at the grasp must keep this clear of the giver's hand points (0: the seed's
    # "any collision": a negative signed distance).
    collision_margin_m: float = 0.0
    # A grasp whose hand, in its taxonomy's initial shape, would pass deeper than
    # `approach_penetration_m` into what the cameras see (object and giver's hand, and
    # `shadow_depth_m` behind it) while still `approach_clear_m` or more short of the grasp is
    # skipped: a finger ahead of the palm then pushes the object out of the giver's hand before the
    # closure (a can lifted 5 cm by the thumb). The last centimetres are the grasp's own contact
    # (the data set allows 1 cm of initial penetration there). 1 (a metre) turns the check off.
    approach_penetration_m: float = 0.003
    approach_clear_m: float = 0.02
    # The cameras look down: a thumb sweeping under the object meets its unseen underside.
    shadow_depth_m: float = 0.03
    max_candidates: int = 200  # grasps tried (collision check and IK) before giving up
    pregrasp_m: float = 0.15  # the seed: the path ends 15 cm back along the approach
    # The joint-space planner (control/planning.py OMPL_PLANNERS): the seed's rrt-connect, or rrt-star
    # (its Table IV ablation).
    joint_planner: str = "rrt-connect"
    max_planning_failures: int = 3  # the seed: the third failed path ends the attempt
    joint_speed_rps: float = 1.2  # the fastest joint along the planned path
    approach_speed_mps: float = 0.1  # the 15 cm straight line
    # The taxonomy's initial to final joints. Fast: the giver lets go once the grip feels firm,
    # and a hand still closing then drops the object.
    close_duration_s: float = 0.6
    # A finger joint this far behind its target, beyond the servo's lag in free motion, is held
    # back by the object; the lag in free motion is the joint's speed times `servo_lag_s` (the
    # hand's position servos, measured on the hand alone: 0.3-0.4 s).
    contact_lag_rad: float = 0.15
    servo_lag_s: float = 0.4
    # A stopped finger presses this much further: near the finger joints' force limit (0.2-0.4 Nm at
    # kp 0.5-1.1 Nm/rad). 0.1 (the data set's closing) left grips under the 5 N the simulated giver
    # waits for before letting go (dex-1: 9 of 60 deliveries timed out waiting, 4 with 0.3).
    squeeze_rad: float = 0.3
    close_settle_s: float = 0.2
    # The shared phases with this seed's values (`--set spine.FIELD=VALUE`); `spine.planning_budget_s`
    # is also the reach's RRT-Connect budget.
    spine: SpineConfig = field(default_factory=lambda: DEX_SPINE)

    def __post_init__(self) -> None:
        if not isinstance(self.model, str) or not self.model:
            raise ConfigError(f"model must be a weights name or a .pt path, got {self.model!r}")
        if not self.model.endswith(".pt") and not (WEIGHTS_DIR / f"{self.model}.pt").is_file():
            have = sorted(p.stem for p in WEIGHTS_DIR.glob("*.pt"))
            raise ConfigError(f"AHG-Net weights {self.model!r} not found; accepted: {', '.join(have)} or a .pt path")
        from handoverkit.grasping.dex_planners import DEX_PLANNERS
        from handoverkit.learning.dex_data.taxonomy import TAXONOMY_NAMES

        if self.planner not in DEX_PLANNERS:
            raise ConfigError(f"unknown grasp planner {self.planner!r}; accepted: {', '.join(DEX_PLANNERS.names())}")
        bad = [t for t in self.taxonomies if t not in TAXONOMY_NAMES]
        if bad or not isinstance(self.taxonomies, tuple):
            raise ConfigError(f"taxonomies must be a tuple of {', '.join(TAXONOMY_NAMES)}; got {self.taxonomies!r}")
        from handoverkit.control.planning import OMPL_PLANNERS

        if self.joint_planner not in OMPL_PLANNERS:
            raise ConfigError(f"unknown joint_planner {self.joint_planner!r}; accepted: {', '.join(OMPL_PLANNERS)}")
        if self.object_cloud not in OBJECT_CLOUDS:
            raise ConfigError(f"object_cloud must be one of {', '.join(OBJECT_CLOUDS)}, got {self.object_cloud!r}")
        if self.giver_side not in GIVER_SIDES:
            raise ConfigError(f"giver_side must be one of {', '.join(GIVER_SIDES)}, got {self.giver_side!r}")
        if not 0.0 <= self.approach_filter_deg <= 180.0:
            raise ConfigError(f"approach_filter_deg must be in [0, 180], got {self.approach_filter_deg}")
        for name in ("pregrasp_m", "joint_speed_rps", "approach_speed_mps", "close_duration_s", "contact_lag_rad"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value > 0):
                raise ConfigError(f"{name} must be a positive number, got {value!r}")
        for name in ("collision_margin_m", "approach_penetration_m", "approach_clear_m", "shadow_depth_m", "squeeze_rad",
                     "close_settle_s", "servo_lag_s"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"{name} must be at least 0, got {getattr(self, name)!r}")
        if not (isinstance(self.max_candidates, int) and self.max_candidates >= 1):
            raise ConfigError(f"max_candidates must be a positive integer, got {self.max_candidates!r}")
        if not (isinstance(self.max_planning_failures, int) and self.max_planning_failures >= 1):
            raise ConfigError(f"max_planning_failures must be a positive integer, got {self.max_planning_failures!r}")
        if self.low_camera is not None and self.low_camera == self.high_camera:
            raise ConfigError("low_camera and high_camera must be two different cameras")
        if self.segmenter not in SEGMENTERS:
            raise ConfigError(f"unknown segmenter {self.segmenter!r}; accepted: {', '.join(SEGMENTERS.names())}")




def default_config() -> DexterousAhgConfig:
    """The seed's values, with the shipped ahg-sim weights."""
    return DexterousAhgConfig()


__all__ = ["DEX_SPINE", "GIVER_SIDES", "HIGH_CAMERAS", "LOW_CAMERAS", "MODULES", "OBJECT_CLOUDS", "TOWARD_ROBOT", "WEIGHTS_DIR",
           "DexPerceptionSettings", "DexterousAhgConfig", "default_config"]
