"""What every five-finger grasp planner is: `DexGraspPlanner` (object points in, ranked grasps out)
and the `PlannerContext` it is built with. The registry of planners by name is in dex_planners.py;
these live apart so that the planner modules (dex_analytic.py, dex_cvae.py) import them while the
registry imports the planner modules.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.grasping.dex_filter import DexGrasp


@dataclass(frozen=True, kw_only=True)
class TaxonomyJoints:
    name: str
    initial_rad: NDArray[np.float64]  # 20, the pre-shape
    final_rad: NDArray[np.float64]  # 20, the grasp


@dataclass(frozen=True, kw_only=True)
class PlannerContext:
    weights: str | Path = "ahg-small"  # AHG-Net's weights: a shipped name or a .pt path
    model: Any = None  # an already loaded net (tests inject one)
    planner_weights: str = ""  # another planner's weights (a .pt path); "": that planner's default
    taxonomies: tuple[TaxonomyJoints, ...] = ()


class DexGraspPlanner(ABC):
    """Object points in, ranked five-finger grasps out (world frame)."""

    name: str = ""

    def prepare(self) -> None:
        """Load what the planner needs (weights) before an episode; nothing by default."""
        return None

    @abstractmethod
    def propose(self, points_m: NDArray[np.float64], *, viewpoint_m: NDArray[np.float64],
                toward_robot: NDArray[np.float64]) -> list[DexGrasp]:
        """Candidates for the object points (N x 3, world), best first; `viewpoint_m` is the
        camera the points were seen from, `toward_robot` the giver-to-robot direction."""


PlannerFactory = Callable[[PlannerContext], DexGraspPlanner]


__all__ = ["DexGraspPlanner", "PlannerContext", "PlannerFactory", "TaxonomyJoints"]
