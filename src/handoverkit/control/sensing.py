"""What a real robot must estimate from its own sensors: does the hand hold the object, and has
the giver let go of it. No simulator truth: only the hand's reported state and the wrist force.

Hold: a closing hand that holds something stops short of where it ends in free air. The
measured closure of some finger joint (1 = its free-air end) stays below `blocked_below`, and,
for a parallel jaw, the jaws stay at least `min_width_m` apart. An object that slips out lets the
hand close on: the belief turns false. Both decisions are debounced over `debounce_s`.

Release: while the giver holds on, the object is shared between two hands; when the giver lets
go, the wrist takes the object's whole weight and the giver's pull goes away at once, so the tared
wrist force jumps: more than `threshold_n` within `window_s` (a pull that drifts is slower), with
an upward part of at least `lift_share_n` (the weight arriving; a squeeze still building pulls
down or sideways). A
giver who no longer touches the object at all (an object the robot has already lifted off an open
palm) changes nothing: after such a lift, that case is recognised by a force that stays put
(within `steady_n` for `steady_s`) with no lateral pull (below `lateral_n`): nothing but gravity
acts on the object. Without a lift this rule is off (a giver who holds on still looks the same).
Known limit: after a lift, a giver who follows the object and holds it perfectly still, pulling
only vertically, reads as released.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.effector import EffectorKind, EffectorState
from handoverkit.core.errors import ConfigError


@dataclass(frozen=True, kw_only=True)
class HoldSensingConfig:
    commanded_above: float = 0.5  # the hand is closing: its closure command is at least this
    # A finger joint whose measured closure stays below this fraction of its free-air closure is
    # blocked by something (the soft hand's joints close empty to 0.97-1.01; around a golf ball the
    # thumb's stop at 0.88, around a 2 x 2 Lego brick one joint at 0.87-0.94).
    blocked_below: float = 0.95
    min_width_m: float = 0.004  # parallel jaw: closer than this means closed on nothing
    # The hand has stopped: its measured closure changed less than this over `debounce_s` (a
    # closing jaw passes every width on its way; only one that stalls has met something).
    stalled_below: float = 0.01
    debounce_s: float = 0.03

    def __post_init__(self) -> None:
        if not (0 < self.commanded_above <= 1 and 0 < self.blocked_below <= 1):
            raise ConfigError("commanded_above and blocked_below must be in (0, 1]")
        if self.min_width_m < 0 or self.debounce_s < 0:
            raise ConfigError("min_width_m and debounce_s must be at least 0")


@dataclass(frozen=True, kw_only=True)
class ReleaseSensingConfig:
    window_s: float = 0.05  # a release changes the wrist force this fast; a drifting pull does not
    threshold_n: float = 0.3  # change of the wrist force over `window_s` that says the load moved
    # ... and its upward part: the arm now carries the object's weight. A squeeze that is still
    # building after the hold was sensed changes the force too, but pulls down or sideways.
    lift_share_n: float = 0.05
    debounce_s: float = 0.02
    steady_s: float = 0.08  # unchanged this long, with no lateral pull: nobody else holds the object
    steady_n: float = 0.05
    lateral_n: float = 0.15
    min_wait_s: float = 0.05  # the grip settles this long before any decision

    def __post_init__(self) -> None:
        for name in ("window_s", "threshold_n", "steady_s", "steady_n", "lateral_n"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)}")
        if self.debounce_s < 0 or self.min_wait_s < 0:
            raise ConfigError("debounce_s and min_wait_s must be at least 0")


class Debounced:
    """A boolean that changes only after its raw value has differed for `hold_s`."""

    value: bool | None
    _since: float | None

    def __init__(self, hold_s: float) -> None:
        self.hold_s, self.value, self._since = hold_s, None, None

    def update(self, raw: bool, t_s: float) -> bool:
        if self.value is None:
            self.value = raw
        if raw == self.value:
            self._since = None
        else:
            self._since = t_s if self._since is None else self._since
            if t_s - self._since >= self.hold_s:
                self.value, self._since = raw, None
        return bool(self.value)


class HoldEstimator:
    def __init__(self, kind: EffectorKind, config: HoldSensingConfig = HoldSensingConfig()) -> None:
        self.kind, self.config = kind, config
        self.reset()

    def reset(self) -> None:
        """Forget the hold: a new grasp starts from no belief."""
        self._belief = Debounced(self.config.debounce_s)
        self._history: list[tuple[float, float]] = []

    def _stalled(self, closure: float, t_s: float) -> bool:
        self._history.append((t_s, closure))
        while len(self._history) > 2 and self._history[1][0] <= t_s - self.config.debounce_s:
            self._history.pop(0)
        t0, c0 = self._history[0]
        return t_s - t0 >= self.config.debounce_s - 1e-9 and abs(closure - c0) < self.config.stalled_below

    def raw(self, state: EffectorState, t_s: float) -> bool:
        cfg = self.config
        # To take hold the hand must have stalled; once it holds, only closing on (past the object)
        # lets go: the jaw shifts a little as the giver lets go, and that is no loss.
        stalled = self._stalled(state.closure, t_s) or bool(self._belief.value)
        if not state.command >= cfg.commanded_above:  # NaN (joint targets) reads as not closing
            return False
        if self.kind is EffectorKind.PARALLEL_JAW:
            return stalled and state.jaw_width_m is not None and state.jaw_width_m >= cfg.min_width_m
        # The joint stopped furthest from its free-air closure decides: a small object blocks one
        # or two joints only, while the others close fully past it.
        closures = state.joint_closures or (state.closure,)
        return stalled and min(closures) < cfg.blocked_below

    def update(self, state: EffectorState, t_s: float) -> bool:
        return self._belief.update(self.raw(state, t_s), t_s)


class ReleaseDetector:
    """`lifted`: the robot has lifted the object away from where the giver offered it (the soft
    seed lifts it off the open palm), so a steady load means nobody else holds it. Without a lift
    a giver who holds on still looks the same, and only the jump of the load counts."""

    def __init__(self, config: ReleaseSensingConfig = ReleaseSensingConfig(), *, lifted: bool = True) -> None:
        self.config, self.lifted = config, lifted
        self.reset()

    def reset(self) -> None:
        self._t0: float | None = None
        self._history: list[tuple[float, NDArray[np.float64]]] = []
        self._changed_since: float | None = None
        self._steady_ref: NDArray[np.float64] | None = None
        self._steady_since = 0.0
        self.released = False

    def update(self, force_n: NDArray[np.float64], t_s: float) -> bool:
        """Feed the tared wrist force (world frame, N); True once the release is sensed."""
        cfg, f = self.config, np.asarray(force_n, float)
        if self.released:
            return True
        self._t0 = t_s if self._t0 is None else self._t0
        self._history.append((t_s, f))
        while len(self._history) > 2 and self._history[1][0] <= t_s - cfg.window_s:
            self._history.pop(0)
        if t_s - self._t0 < cfg.min_wait_s:
            return False
        change = f - self._history[0][1]
        jump = float(np.linalg.norm(change)) > cfg.threshold_n and float(change[2]) > cfg.lift_share_n
        if jump:
            self._changed_since = t_s if self._changed_since is None else self._changed_since
            if t_s - self._changed_since >= cfg.debounce_s:
                self.released = True
        else:
            self._changed_since = None
        if self._steady_ref is None or float(np.linalg.norm(f - self._steady_ref)) > cfg.steady_n:
            self._steady_ref, self._steady_since = f, t_s
        elif self.lifted and float(np.linalg.norm(f[:2])) < cfg.lateral_n and t_s - self._steady_since >= cfg.steady_s:
            self.released = True
        return self.released


__all__ = ["Debounced", "HoldEstimator", "HoldSensingConfig", "ReleaseDetector", "ReleaseSensingConfig"]
