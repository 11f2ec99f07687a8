"""Grasp planners for the five-finger hand, one registry, selectable by name in the dexterous
pipeline's configuration (`DexterousAhgConfig.planner`): each turns the precise object points
(world) into `DexGrasp` candidates, best first, which the pipeline then filters by approach,
checks against the giver's hand and plans a path to (pipelines/dexterous/strategy.py), so planners can
be compared with the rest of the system unchanged (the seed's Table V, 002 Sec. VII-G).

- `ahg`: AHG-Net (the seed's planner; learning/ahg, loaded on first use: the net's adapter is the
  one place grasping reaches into learning, lazily, so importing this module stays light).
- `analytic`: a model-free search over the partial cloud (grasping/dex_analytic.py): approach
  directions from the robot's side, the object's principal axes for the hand's roll, each
  taxonomy's grasp joints, scored by finger contacts and palm distance.
- `cvae`: a conditional VAE over hand configurations on a PointNet feature (grasping/dex_cvae.py),
  in the spirit of the seed's DVGG; its weights are trained here on the simulator's grasps.

A planner gets a `PlannerContext`: the pipeline's weights name and an injected model (tests), and
the taxonomies as (name, initial joints, grasp joints), which the pipeline reads from the taxonomy
table (grasping knows no data set). The base class and the context are in dex_planner_base.py, which
the planner modules import while this registry imports them.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.registry import Registry
from handoverkit.grasping.dex_filter import DexGrasp, grasps_from_prediction
from handoverkit.grasping.dex_planner_base import DexGraspPlanner, PlannerContext, PlannerFactory, TaxonomyJoints

DEX_PLANNERS: Registry[PlannerFactory] = Registry("dexterous grasp planner")


class AhgNetPlanner(DexGraspPlanner):
    name = "ahg"

    def __init__(self, context: PlannerContext) -> None:
        self.context = context
        self.model = context.model

    def prepare(self) -> None:
        if self.model is None:
            import torch

            from handoverkit.learning.ahg.predict import load_model

            torch.set_num_threads(1)  # the control loop shares the CPU
            self.model = load_model(self.context.weights)

    def propose(self, points_m: NDArray[np.float64], *, viewpoint_m: NDArray[np.float64],
                toward_robot: NDArray[np.float64]) -> list[DexGrasp]:
        from handoverkit.learning.ahg.predict import predict_grasps

        self.prepare()
        pred = predict_grasps(self.model, points_m, viewpoint_m=viewpoint_m, max_candidates=10**6)
        # The net names taxonomies with underscores; the taxonomy table with hyphens.
        return [replace(g, taxonomy=g.taxonomy.replace("_", "-"))
                for g in grasps_from_prediction(pred.candidates, points_m)]


def _analytic(context: PlannerContext) -> DexGraspPlanner:
    from handoverkit.grasping.dex_analytic import AnalyticDexPlanner

    return AnalyticDexPlanner(context)


def _cvae(context: PlannerContext) -> DexGraspPlanner:
    from handoverkit.grasping.dex_cvae import CvaeDexPlanner

    return CvaeDexPlanner(context)


DEX_PLANNERS.add("ahg", AhgNetPlanner)
DEX_PLANNERS.add("analytic", _analytic)
DEX_PLANNERS.add("cvae", _cvae)

__all__ = ["DEX_PLANNERS", "AhgNetPlanner", "DexGraspPlanner", "PlannerContext", "PlannerFactory", "TaxonomyJoints"]
