"""Each seed system as a named composition of the layers above, in one registry.

    PIPELINES.get("soft-open-palm").build()  # a policy (the handover spine) the episode runner drives

Each pipeline is a folder with the same files: config.py (its config dataclass with the spine's
phases nested, `default_config()`), perception.py, grasp.py (pure functions), strategy.py (the
spine's strategy interface), its registration in its `__init__.py`.

A pipeline never imports the simulator: it sees only the Robot interface (control/robots/base.py).
"""
from __future__ import annotations

from handoverkit.pipelines import (
    dexterous,  # noqa: F401  (registers dexterous-ahg)
    fed_hanet,  # noqa: F401  (registers fed-hanet-fpp, fed-hanet-mv)
    robot_to_human,  # noqa: F401  (registers r2h-rule, r2h-observation, r2h-random)
    soft_open_palm,  # noqa: F401  (registers soft-open-palm, soft-baseline-pinch)
)
from handoverkit.pipelines.registry import PIPELINES, PipelineEntry, register_pipeline

__all__ = ["PIPELINES", "PipelineEntry", "register_pipeline"]
