"""Commands to a robot that plays back what a robot sensed (a recording, a ROS bag): they do
nothing, because the recording already holds the arm's motion; the indicator is kept for reports."""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import ImpedanceGains, Indicator
from handoverkit.core.effector import EffectorCommand
from handoverkit.core.geometry import Pose


class PlaybackCommands:
    """Mixed into a played-back `Robot` before `Robot`: every motion and hand command is a no-op."""

    indicator: Indicator = Indicator.READY

    def command_effector(self, command: EffectorCommand) -> None:
        pass

    def servo_joints(self, q_rad: NDArray[np.float64]) -> None:
        pass

    def track_tool(self, pose: Pose) -> bool:
        return True  # the recorded arm was wherever it was: nothing to fail at

    def set_impedance(self, target: Pose, gains: ImpedanceGains, posture_rad: NDArray[np.float64] | None = None) -> None:
        pass

    def yield_to_contact(self) -> None:
        pass

    def stop(self) -> None:
        pass

    def show(self, indicator: Indicator) -> None:
        self.indicator = indicator


__all__ = ["PlaybackCommands"]
