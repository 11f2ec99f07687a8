"""Policies by name: every registered pipeline, and the bench's ground-truth oracle baseline."""
from __future__ import annotations

from handoverkit.bench.oracle import OracleParallelJaw
from handoverkit.bench.oracle_r2h import OracleRobotToHuman
from handoverkit.core.registry import Registry
from handoverkit.pipelines import PIPELINES
from handoverkit.pipelines.registry import PipelineEntry, register_pipeline

POLICIES: Registry[PipelineEntry] = Registry("policy")
register_pipeline(OracleParallelJaw, None, "bench baseline: parallel-jaw grasp from the simulator's ground truth "
                  "(an upper bound, not a pipeline)", registry=POLICIES)
register_pipeline(OracleRobotToHuman, None, "bench baseline: r2h-rule with the object's true pose and model "
                  "(an upper bound, not a pipeline)", registry=POLICIES)
for _name in PIPELINES:
    POLICIES.add(_name, PIPELINES.get(_name))

__all__ = ["POLICIES"]
