"""Experiment perturbations of a pipeline: what an experiment changes in what a pipeline perceives,
kept out of the pipeline itself.

    entry = with_center_error(POLICIES.get("soft-open-palm"), (0.01, -0.02))
    entry.build(config)  # the soft strategy plans from its box moved 1 cm and -2 cm
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from handoverkit.control.handover import Motion
from handoverkit.control.robots.base import Robot
from handoverkit.core.errors import ConfigError
from handoverkit.core.observations import OrientedBox
from handoverkit.pipelines.registry import PipelineEntry
from handoverkit.pipelines.soft_open_palm.strategy import SoftHandover


def shifted_box(box: OrientedBox, error_m: tuple[float, float]) -> OrientedBox:
    """The box moved by `error_m` along its shortest and longest in-plane sides (the soft seed's
    Experiment 2: an error added to the estimated box centre; the object itself stays where it is)."""
    if not any(error_m):
        return box
    R = box.R_frame_box  # columns: longest in-plane side, shortest in-plane side, hand normal
    shift = R[:, 1] * error_m[0] + R[:, 0] * error_m[1]
    return OrientedBox(center_m=np.asarray(box.center_m) + shift, R_frame_box=R, extent_m=box.extent_m, frame=box.frame)


def with_center_error(entry: PipelineEntry, error_m: tuple[float, float]) -> PipelineEntry:
    """`entry` (a soft pipeline) whose strategy plans from its estimated box moved by `error_m` (m,
    along the box's shortest and longest in-plane sides); (0, 0): `entry` itself."""
    if not any(error_m):
        return entry
    base = entry.strategy
    if not issubclass(base, SoftHandover):
        raise ConfigError(f"a box-centre error applies to the soft pipelines; {entry.name} is not one")
    error = (float(error_m[0]), float(error_m[1]))

    def observe(self: SoftHandover, robot: Robot, motion: Motion) -> bool:
        stable = base.observe(self, robot, motion)
        if self.box is not None:
            self.box = shifted_box(self.box, error)
        return stable

    return replace(entry, strategy=type(base.__name__, (base,), {"observe": observe, "__module__": __name__}))


__all__ = ["shifted_box", "with_center_error"]
