"""One exception hierarchy: every error handoverkit raises on purpose derives from HandoverkitError.

Messages say what was wrong and what is accepted, so the command line can print them as one line.
"""
from __future__ import annotations

from collections.abc import Iterable


class HandoverkitError(Exception):
    """Base of every error raised on purpose by handoverkit."""


class ConfigError(HandoverkitError, ValueError):
    """A configuration value is out of range or of the wrong kind."""


class UnknownNameError(HandoverkitError, KeyError):
    """A name was looked up in a registry that does not hold it."""

    def __init__(self, kind: str, name: str, accepted: Iterable[str]) -> None:
        self.kind, self.name, self.accepted = kind, name, sorted(accepted)
        super().__init__(f"unknown {kind} {name!r}; accepted: {', '.join(self.accepted)}")

    def __str__(self) -> str:  # KeyError would otherwise quote the whole message
        return str(self.args[0])


class SceneError(HandoverkitError):
    """A scene cannot be built or is physically impossible (e.g. an object inside the hand)."""


class SimulationError(HandoverkitError):
    """The physics became invalid (NaN, exploding contacts)."""


class SensorError(HandoverkitError):
    """A sensor frame is missing, corrupt or inconsistent with its intrinsics."""


class ResultsError(HandoverkitError):
    """A results file (JSON lines of episode outcomes) holds something that is not an outcome."""


class ObservationError(HandoverkitError, ValueError):
    """An observation (hand, box, point cloud) has arrays of the wrong shape or non-finite values."""


class PerceptionError(HandoverkitError):
    """A perception stage cannot produce its output from this input (the frame is valid but unusable)."""


class NoHandError(PerceptionError):
    """No hand was detected, or the detected hand lies outside the image."""


class HandDepthMissingError(PerceptionError):
    """The depth image has no usable reading at the hand position."""


class TooFewKeypointsError(PerceptionError):
    """Too few hand keypoints have valid depth to fit the hand plane."""


class TooFewPointsError(PerceptionError):
    """A point cloud holds too few (or degenerate) points for the requested geometry."""


class PlanningError(HandoverkitError):
    """No grasp or motion could be planned from this observation; the message says why."""


class RobotConnectionError(HandoverkitError):
    """A real robot cannot be reached: nothing answers at its address, or it refused the connection."""


class SpineError(HandoverkitError):
    """A flow asked the handover spine for a phase change its transition table does not hold (a bug)."""


class EpisodeEndedError(HandoverkitError):
    """A Gymnasium environment was stepped after its episode ended (the robot is stopped); reset it first."""
