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



def effector_mismatch(policy: str, effector: str, where: str = "the scene") -> str | None:
    """Why `policy` cannot drive the end-effector `effector` of `where` (it is made for another
    kind), naming the end-effectors that fit; None when it can. Both names are checked."""
    from handoverkit.sim.effectors import EFFECTORS

    kind = POLICIES.get(policy).effector_kind
    if kind is None or EFFECTORS.get(effector).kind is kind:
        return None
    fitting = [e for e in EFFECTORS.names() if EFFECTORS.get(e).kind is kind]
    return (f"policy {policy!r} needs a {kind.value.replace('_', '-')} end-effector; {where} has {effector!r}; "
            f"end-effectors that fit: {', '.join(fitting)}")


__all__ = ["POLICIES", "effector_mismatch"]
