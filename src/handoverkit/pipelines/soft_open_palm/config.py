"""The configuration of the soft open-palm pipelines (soft-open-palm and soft-baseline-pinch): every
seed value in one frozen dataclass, validated before a run starts, the spine's phases nested in it.

The seed's Experiment 2 (an error added to the estimated box centre) is an experiment's
perturbation, not a setting: bench/perturbations.py.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from handoverkit.control.handover import SpineConfig
from handoverkit.core.errors import ConfigError
from handoverkit.perception.box import StabilityConfig
from handoverkit.perception.hand_search import HandSearchConfig
from handoverkit.perception.segmenter import SEGMENTERS

PREFERRED_CAMERAS = ("palm-kinect", "side")
DEFAULT_PRESHAPE = 0.35  # the seed's Kinect v1 above the palm; else the side Kinect


SOFT_SPINE = SpineConfig(
    perception_period_s=0.05,  # simulated time between frames (render + chain ~50-80 ms wall)
    perception_timeout_s=6.0,  # on a Kinect v1 the first stable box of a small object takes 1-4 s of frames
    transit_speed_mps=0.45, angular_speed_rps=2.5, settle_s=0.25,
    lift_m=0.08, lift_speed_mps=0.10, release_timeout_s=3.0, retreat="home",
    carry_speed_mps=0.2,  # with the object: back to the initial position and on to the goal, palm down
    home_hold_s=2.0,  # the seed: back to the initial configuration, held there 2 s
    safety_fraction=0.5)


@dataclass(frozen=True, kw_only=True)
class SoftHandoverConfig:
    camera: str | None = None  # None: the first of PREFERRED_CAMERAS the scene has
    segmenter: str = "model-free"  # a name in perception.segmenter.SEGMENTERS
    # MediaPipe on the whole frame, then zoomed windows, then the last hand for a few frames
    # (perception/hand_search.py); HandSearchConfig(window_px=(), mirror=False, carry_frames=0): single images.
    hand_search: HandSearchConfig = HandSearchConfig()
    # MediaPipe's tracking mode on the whole frames (the palm detector runs only while no hand is
    # followed: about half the keypoint time); False: every frame as a single image, as before.
    mediapipe_tracking: bool = True
    # The seed's "volume and position stop changing" on the running median of 5 boxes (a quarter
    # of a second at the 20 Hz frame rate here): 10 smoothed boxes within 1 cm of their mean and
    # within 20 % in volume (perception/box.py's defaults; the seed gives no numbers).
    # Thin objects: sides steady within 5 mm pass as steady though their volume is not, and up to
    # two frames in a row without a box (too few points) do not restart the count.
    stability: StabilityConfig = StabilityConfig(median_of=5, max_extent_change_m=0.005, missing_frames=2)
    # Thin or dark objects (a marker, a badge holder on the palm) leave a Kinect v1 frame a handful
    # of points above the hand plane, too few for a box. A frame with fewer than
    # `accumulate_below_points` object points adds them to those of up to `accumulate_frames`
    # earlier such frames (world frame) taken while the hand stayed within `accumulate_hand_still_m`,
    # and the box is fitted to them all. 0: each frame alone, as the seed.
    accumulate_below_points: int = 40
    accumulate_frames: int = 10
    accumulate_hand_still_m: float = 0.01
    # Boxes whose minor in-plane side is at least this fraction of the major one are "round": the
    # seed's "y along the shortest side" is then arbitrary, and the fingers are laid along the
    # giver's hand instead (wrist to middle knuckle, from the keypoints), pointing to its wrist.
    round_ratio: float = 0.75
    # The most the fingers may point across the giver's hand (deg between the fingers and the hand's
    # wrist-to-knuckle axis in the plane); 90: any orientation, as the seed. Lower: orientations that
    # lay the fingers across the hand, whose closing cage can wrap the hand's edge, are not tried.
    max_across_hand_deg: float = 90.0
    offset_m: float = 0.08  # the seed's "fixed offset" above the box centre (not given there)
    # ... raised where the hand would not clear the object there: the soft hand's fingers and
    # thumb reach up to `Robot.effector.closing_reach_m` (6.5 cm) past the tool point, so over a
    # tall box (a standing Lego brick, a cup) the seed's offset put the thumb into the object or
    # the giver's fingers at the end of the transit (232 N once, on a pitched hand). The approach
    # pose keeps every part of the hand `approach_clearance_m` above the box top.
    approach_clearance_m: float = 0.02
    below_plane_m: float = 0.02  # the descent may end this far past the estimated hand plane
    dwell_s: float = 0.4  # a descent that reached its end waits this long for the compliant hand to settle
    # soft-open-palm: the hand turned about its tool y axis, fingertips toward the palm, while it
    # descends along the hand normal (0: the seed's palm parallel to the giver's).
    approach_tilt_deg: float = 0.0
    # soft-open-palm: while the hand closes, its impedance target goes on this far along the descent
    # (ramped with the closure), so the hand keeps pressing on the palm by up to z stiffness x this
    # (0: the seed, the target stays where the descent stopped).
    press_while_closing_m: float = 0.0
    # Synergy closure during the approach (0 open, 1 closed); None: the hand's own pre-shape
    # (`EffectorInfo.preshape_closure`: soft-hand 0.35, soft-hand-iit 0.22, the same finger shape), or
    # DEFAULT_PRESHAPE for a hand that gives none.
    preshape: float | None = None
    descent_speed_mps: float = 0.06
    # The seed gives no number. 5 N: 5x the largest tared force measured while descending in free
    # space (below 1 N), well under what people find uncomfortable (the ISO/TS 15066 hand limit is
    # 140 N), and enough for the hand to settle onto the palm before it closes.
    force_threshold_n: float = 5.0
    z_stiffness_n_per_m: float = 200.0  # compliant_z's defaults: 200 N/m on z, 2000 N/m elsewhere
    stiff_n_per_m: float = 2000.0
    palm_clearance_m: float = 0.01  # baseline: the closing hand stays this far above the hand plane
    pinch_margin_m: float = 0.015  # baseline, pinching hand: the pads' clearance on each side of the object before closing
    close_duration_s: float = 1.0  # the synergy ramps from the pre-shape to closed (the SoftHand's motor takes ~1 s)
    # The shared phases with this seed's values (`--set spine.FIELD=VALUE`): lift along the hand
    # normal, back to the initial position, hold there, carry. `settle_s` also settles the closed
    # hand and the ended descent.
    spine: SpineConfig = field(default_factory=lambda: SOFT_SPINE)

    def __post_init__(self) -> None:
        for name in ("offset_m", "descent_speed_mps", "force_threshold_n", "z_stiffness_n_per_m", "stiff_n_per_m",
                     "close_duration_s", "approach_clearance_m"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)}")
        if self.preshape is not None and not 0.0 <= self.preshape < 1.0:
            raise ConfigError(f"preshape must be in [0, 1), got {self.preshape}")
        if self.accumulate_below_points < 0 or self.accumulate_frames < 1 or not self.accumulate_hand_still_m > 0:
            raise ConfigError("accumulate_below_points must be >= 0, accumulate_frames >= 1 and accumulate_hand_still_m "
                              f"positive; got {self.accumulate_below_points}, {self.accumulate_frames}, "
                              f"{self.accumulate_hand_still_m}")
        if not 0.0 <= self.press_while_closing_m <= 0.1:
            raise ConfigError(f"press_while_closing_m must be in [0, 0.1] m, got {self.press_while_closing_m}")
        if not -60.0 <= self.approach_tilt_deg <= 60.0:
            raise ConfigError(f"approach_tilt_deg must be in [-60, 60] deg, got {self.approach_tilt_deg}")
        if not 0.0 <= self.max_across_hand_deg <= 90.0:
            raise ConfigError(f"max_across_hand_deg must be in [0, 90] deg, got {self.max_across_hand_deg}")
        SEGMENTERS.get(self.segmenter)


def default_config() -> SoftHandoverConfig:
    """The seed's values (both soft pipelines share them)."""
    return SoftHandoverConfig()


__all__ = ["DEFAULT_PRESHAPE", "PREFERRED_CAMERAS", "SOFT_SPINE", "SoftHandoverConfig", "default_config"]
