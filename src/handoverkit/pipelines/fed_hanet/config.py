"""The configuration of the Fed-HANet pipelines (fed-hanet-fpp, fed-hanet-mv): every seed value in
one frozen dataclass, validated before a run starts, the spine's phases (the hand-in mode included)
nested in it."""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from handoverkit.control.handover import SpineConfig
from handoverkit.core.errors import ConfigError

WEIGHTS = ("fed-hanet", "fed-hanet-depth", "central-hanet")  # shipped in learning/hanet/weights/


FED_SPINE = SpineConfig(
    perception_period_s=0.05,
    perception_timeout_s=12.0,  # FPP tours five views (a few seconds of arm motion)
    transit_speed_mps=0.35, angular_speed_rps=1.2, settle_s=0.15, confirm_timeout_s=1.5,
    release_timeout_s=3.0, pull_m=0.03, let_go_wait_s=0.3, retreat="home", carry_speed_mps=0.25, safety_fraction=0.5,
    hand_in=True,  # the seed's hand-in mode for out-of-reach targets
    hand_in_trigger_n=3.0,  # the seed's F/T threshold (no number given)
    hand_in_timeout_s=10.0)


@dataclass(frozen=True, kw_only=True)
class FedHANetConfig:
    weights: str = "fed-hanet"  # a name in WEIGHTS or a path to a .pt with its .pt.json sidecar
    psi_deg: tuple[float, ...] = (0.0, 22.5, 45.0, 67.5, 90.0)  # the seed's five approach directions
    pregrasp_m: float = 0.04  # the seed: pre-grasp 4 cm before the target, from the finger length
    approach_speed_mps: float = 0.02  # the seed's slowed final approach (no number given)
    grasp_depth_m: float = 0.015  # the pads' centre this far past the seen surface (the pads are 2 cm long)
    view_distance_m: float = 0.30  # camera to the object in each view (HA-Rotated: 10-40 cm ranges)
    view_elevation_deg: float = 45.0  # views look down on the object by this much (the wrist stays near home)
    view_settle_s: float = 0.2  # still this long at a view pose before the frame is taken
    view_joint_speed_rps: float = 1.5  # the tour moves in joint space, fastest joint at most this fast
    search_point_m: tuple[float, float, float] = (0.55, 0.0, 0.25)  # robot base frame: where offers are looked for
    missing_depth_step_m: float = 0.02  # the seed: no depth at the target, move 2 cm toward it, retry
    missing_depth_retries: int = 2
    depth_clip_m: float = 0.75  # the seed's clip: farther is background
    closed_loop: bool = True  # FPP: re-predict while approaching (the seed's closed-loop design)
    closed_loop_hz: float = 10.0  # the seed: 0.031 s per frame, 10 fps
    freeze_within_m: float = 0.015  # the target stops following once the jaws are this near
    track_gate_m: float = 0.03  # a re-predicted target farther than this from the last one is another grasp
    # The target follows a re-prediction at most this fast (a step of speed / closed_loop_hz per
    # frame): a target that jumped the whole gap at once drove the open jaws into the giver's
    # fingers at 0.1-0.13 m/s (docs/safety.md).
    track_speed_mps: float = 0.05
    jaw_clearance_m: float = 0.005  # each jaw clears the object by this much when it closes over it
    # Not in the seed (its network learnt to keep off hands): a candidate whose jaws, on the way in
    # or closing, come within `hand_clearance_m` of the giver's fingers as MediaPipe finds them in
    # the frames and their depth is skipped. False: the network alone, as the seed.
    avoid_hand: bool = True
    hand_clearance_m: float = 0.02  # fed-handover: 1 cm pinched the giver in 12 of 64 MV trials, 2 cm in 5
    max_reach_from_home_m: float = 0.60  # the seed: reachable within 50-60 cm of the home position
    top_k: int = 30  # candidates a view offers: the finger checks rule out many near a pinched object
    min_separation_px: int = 8
    scene_cameras: tuple[str, ...] = ("front", "side")  # MV: the two calibrated scene cameras
    view_width_px: int = 320  # MV virtual views (the wrist camera's width here)
    # The shared phases with this seed's values (`--set spine.FIELD=VALUE`), the hand-in mode included.
    spine: SpineConfig = field(default_factory=lambda: FED_SPINE)

    def __post_init__(self) -> None:
        if self.weights not in WEIGHTS and not self.weights.endswith(".pt"):
            raise ConfigError(f"weights must be one of {', '.join(WEIGHTS)} or a path ending in .pt, got {self.weights!r}")
        if not self.psi_deg or any(not 0.0 <= p <= 90.0 for p in self.psi_deg):
            raise ConfigError(f"psi_deg must be directions in [0, 90] deg (the seed: 0, 22.5, 45, 67.5, 90), got {self.psi_deg}")
        for name in ("pregrasp_m", "approach_speed_mps", "view_distance_m", "view_joint_speed_rps", "missing_depth_step_m",
                     "depth_clip_m", "closed_loop_hz", "track_gate_m", "track_speed_mps", "max_reach_from_home_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value > 0):
                raise ConfigError(f"{name} must be a positive number, got {value!r}")
        for name in ("grasp_depth_m", "view_settle_s", "freeze_within_m", "jaw_clearance_m", "hand_clearance_m"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"{name} must be at least 0, got {getattr(self, name)!r}")
        if not 0.0 <= self.view_elevation_deg <= 60.0:
            raise ConfigError(f"view_elevation_deg must be in [0, 60] deg, got {self.view_elevation_deg}")
        if self.freeze_within_m >= self.pregrasp_m:
            raise ConfigError(f"freeze_within_m ({self.freeze_within_m}) must be below pregrasp_m ({self.pregrasp_m})")
        if self.missing_depth_retries < 0 or self.top_k < 1 or self.min_separation_px < 0:
            raise ConfigError("missing_depth_retries and min_separation_px must be >= 0 and top_k >= 1")
        if not 64 <= self.view_width_px <= 1280:
            raise ConfigError(f"view_width_px must be in [64, 1280], got {self.view_width_px}")


@dataclass(frozen=True, kw_only=True)
class FedHANetFPPConfig(FedHANetConfig):
    """fed-hanet-fpp's: observed every control period (`spine.perception_period_s` 0), since its
    `observe` drives the wrist camera's tour itself."""

    spine: SpineConfig = field(default_factory=lambda: replace(FED_SPINE, perception_period_s=0.0))


def default_config(name: str = "fed-hanet-mv") -> FedHANetConfig:
    """The seed's values for `fed-hanet-mv` or `fed-hanet-fpp` (observed every control period)."""
    if name not in ("fed-hanet-mv", "fed-hanet-fpp"):
        raise ConfigError(f"no Fed-HANet pipeline {name!r}; accepted: fed-hanet-fpp, fed-hanet-mv")
    return FedHANetFPPConfig() if name == "fed-hanet-fpp" else FedHANetConfig()


__all__ = ["FED_SPINE", "WEIGHTS", "FedHANetConfig", "FedHANetFPPConfig", "default_config"]
