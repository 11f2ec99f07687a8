"""The planning failure that tells the spine where to wait: part of the one exception hierarchy
(a `PlanningError`), kept out of core/errors.py because it carries a pose and an effector command
and errors.py is what every core module, effector.py included, imports first."""
from __future__ import annotations

from handoverkit.core.effector import EffectorCommand
from handoverkit.core.errors import PlanningError
from handoverkit.core.geometry import Pose


class UnreachableError(PlanningError):
    """The planned grasp is beyond the arm's reach. `closest` is the nearest reachable tool pose
    toward it (or None), where hand-in mode waits; `preshape` the hand's shape while waiting."""

    def __init__(self, message: str, closest: Pose | None = None, preshape: EffectorCommand | None = None) -> None:
        super().__init__(message)
        self.closest, self.preshape = closest, preshape


__all__ = ["UnreachableError"]
