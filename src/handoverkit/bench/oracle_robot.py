"""Ground truth for the bench's baselines, outside control: the spine and every pipeline see a
`Robot`; only a strategy marked `GroundTruthBaseline` (the oracles) asks the robot for the
simulator's truth, and only an `OracleRobot` answers. The episode runner gives one to a baseline
and a plain `SimRobot` to everything else."""
from __future__ import annotations

from typing import Any

from handoverkit.control.robots.base import Robot
from handoverkit.control.robots.sim import SimRobot
from handoverkit.core.errors import ConfigError
from handoverkit.sim.world import SimWorld


class OracleRobot(SimRobot):
    """A `SimRobot` that also answers the simulator's truth (`truth`), for the bench's baselines only."""

    def __init__(self, world: SimWorld, *, camera_noise: bool = True) -> None:
        super().__init__(world, camera_noise=camera_noise)
        self.truth = world


class GroundTruthBaseline:
    """Marks a strategy that reads the simulator's truth: a bench baseline (an upper bound to compare
    pipelines with), never a pipeline. It runs only on an `OracleRobot` and cannot be replayed."""


def truth_of(robot: Robot | Any) -> SimWorld:
    """The simulator behind `robot`, through any wrappers (their `inner`); ConfigError unless it is an `OracleRobot`."""
    r = robot
    while not isinstance(r, OracleRobot):
        r = getattr(r, "inner", None)
        if r is None:
            raise ConfigError("the oracle reads ground truth: it runs only in the simulated benchmark, on an OracleRobot")
    return r.truth


def robot_for(strategy: object, world: SimWorld) -> SimRobot:
    """The robot an episode gives `strategy`: an `OracleRobot` for a ground-truth baseline, else a `SimRobot`."""
    return OracleRobot(world) if isinstance(strategy, GroundTruthBaseline) else SimRobot(world)


__all__ = ["GroundTruthBaseline", "OracleRobot", "robot_for", "truth_of"]
