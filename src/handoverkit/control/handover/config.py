"""The spine's configuration: the shared phases' parameters; each pipeline sets its seed's values."""
from __future__ import annotations

from dataclasses import dataclass, field

from handoverkit.control.sensing import HoldSensingConfig, ReleaseSensingConfig
from handoverkit.core.errors import ConfigError

# Yielding this long, the force still above yield_fraction, before the grasp: the try ends.
YIELD_BEFORE_ABORT_S = 0.1


@dataclass(frozen=True, kw_only=True)
class SpineConfig:
    """The shared phases' parameters; each pipeline sets its seed's values."""

    perception_period_s: float = 0.05  # time between frames; 0: every control period
    perception_timeout_s: float = 6.0  # no plan by then: perception failure
    transit_speed_mps: float = 0.45
    angular_speed_rps: float = 2.5
    settle_s: float = 0.25  # still at the pre-grasp pose before the approach; the wrist is tared here
    lift_m: float = 0.0  # after closing, move this far along the plan's lift direction (0: none)
    lift_speed_mps: float = 0.10
    confirm_timeout_s: float = 0.1  # the hold must be sensed within this after the closure (and lift)
    release_timeout_s: float = 3.0
    # Once the hold is confirmed, pull the object this far back along the approach while waiting
    # for the giver to let go (0: hold still). The parallel-jaw seed's robot heads home once the
    # jaws close, and its participants let go when they feel the pull.
    pull_m: float = 0.0
    pull_speed_mps: float = 0.03
    let_go_wait_s: float = 0.0  # after the release, wait this long (the giver's fingers open)
    retreat: str = "home"  # "home": back to the start position, palm kept; "back_out": along the approach
    back_out_m: float = 0.08
    back_out_speed_mps: float = 0.12
    carry_speed_mps: float = 0.2
    home_hold_s: float = 0.0  # hold at the retreat pose this long before carrying
    safety_fraction: float = 0.5  # motions pause above this fraction of the force limit
    # Above this fraction the arm yields (gravity-compensated and damped: it gives way to the
    # person within the period) and the phase's commands are skipped, until the force is back
    # under `safety_fraction`; the tool move in progress then restarts from where the arm is.
    yield_fraction: float = 0.6
    # ISO/TS 15066 power and force limiting: a tool move of the reach or the hand-in wait that
    # comes within `near_person_m` of the perceived object (in the giver's hand; human-to-robot
    # strategies only) runs at most at `near_person_speed_mps` (its peak speed; the motion clock
    # runs slower). 0 m: off.
    near_person_m: float = 0.15
    near_person_speed_mps: float = 0.12
    back_off_m: float = 0.05
    back_off_speed_mps: float = 0.05
    hand_in: bool = False  # an unreachable grasp waits for the object to be handed in
    hand_in_trigger_n: float = 3.0  # tared wrist force that says the object was pushed into the hand
    hand_in_timeout_s: float = 10.0
    # The hand-in move's peak speed: all the way toward the person's hand, which may be in its path.
    # At the near-person 0.12 m/s it hit the giver's palm with 144-188 N in two v2 offers (at 0.064
    # m/s: 71-90 N); the seed gives no speed.
    hand_in_speed_mps: float = 0.06
    # Robot-to-human: carrying the object to the receiver, gently (a heavy head held at one end
    # creeps in the jaws): along a straight tool line, or in joint space where it cannot be followed.
    present_speed_mps: float = 0.25
    present_angular_speed_rps: float = 0.6
    present_joint_speed_rps: float = 0.4
    planning_budget_s: float = 1.0  # RRT-Connect's time for a joint path (the dexterous seed's 1 s)
    take_trigger_n: float = 2.5  # robot-to-human: tared wrist force that says the receiver pulls
    take_confirm_s: float = 0.05  # ... held this long (one noisy sample is not a pull)
    take_timeout_s: float = 10.0
    open_wait_s: float = 0.4  # after the jaws open, before backing out: the receiver's hand takes the load
    sensor_timeout_s: float = 1.0  # a sensor read failing this long, outside PERCEIVE: perception failure
    # Tries per delivery (the dexterous seed counts 1.26-1.94 approaches per delivery): a grasp that
    # holds nothing, one lost before the release or too loose for the giver to let go, or a plan
    # that finds no grasp is tried again from perception (the hand opened, backed out and home
    # first), up to this many tries in all.
    max_attempts: int = 1
    hold: HoldSensingConfig = field(default_factory=HoldSensingConfig)
    release: ReleaseSensingConfig = field(default_factory=ReleaseSensingConfig)

    def __post_init__(self) -> None:
        for name in ("perception_timeout_s", "transit_speed_mps", "angular_speed_rps",
                     "lift_speed_mps", "pull_speed_mps", "confirm_timeout_s", "release_timeout_s",
                     "back_out_m", "back_out_speed_mps",
                     "carry_speed_mps", "back_off_m", "back_off_speed_mps", "hand_in_trigger_n", "hand_in_timeout_s",
                     "hand_in_speed_mps",
                     "present_speed_mps", "present_angular_speed_rps", "present_joint_speed_rps", "planning_budget_s",
                     "take_trigger_n", "take_timeout_s", "sensor_timeout_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value > 0):
                raise ConfigError(f"{name} must be a positive number, got {value!r}")
        for name in ("perception_period_s", "settle_s", "lift_m", "let_go_wait_s", "home_hold_s", "take_confirm_s", "open_wait_s"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"{name} must be at least 0, got {getattr(self, name)!r}")
        if not (isinstance(self.max_attempts, int) and self.max_attempts >= 1):
            raise ConfigError(f"max_attempts must be an integer >= 1, got {self.max_attempts!r}")
        if self.retreat not in ("home", "back_out"):
            raise ConfigError(f"retreat must be 'home' or 'back_out', got {self.retreat!r}")
        if not 0.0 < self.safety_fraction <= 1.0:
            raise ConfigError(f"safety_fraction must be in (0, 1], got {self.safety_fraction}")
        if not 0.0 < self.yield_fraction <= 1.0:
            raise ConfigError(f"yield_fraction must be in (0, 1] (below safety_fraction it acts at "
                              f"safety_fraction), got {self.yield_fraction}")
        if not (self.near_person_m >= 0 and self.near_person_speed_mps > 0):
            raise ConfigError(f"near_person_m must be >= 0 and near_person_speed_mps > 0, got "
                              f"{self.near_person_m}, {self.near_person_speed_mps}")

