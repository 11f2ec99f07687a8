"""The dexterous five-finger handover (seed 002): `dexterous-ahg`.

    config.py      DexterousAhgConfig (perception settings and the spine's phases nested), default_config()
    perception.py  the input, points and filter modules on the two cameras' frames
    grasp.py       the approach direction, the checks before the arm is asked, the finger closure (pure)
    strategy.py    DexterousAhg: the spine's strategy interface (the planner, IK, RRT-Connect)
"""
from __future__ import annotations

from handoverkit.pipelines.dexterous.config import DEX_SPINE, DexPerceptionSettings, DexterousAhgConfig, default_config
from handoverkit.pipelines.dexterous.strategy import DexterousAhg
from handoverkit.pipelines.registry import register_pipeline

register_pipeline(DexterousAhg, DexterousAhgConfig,
                  "dexterous five-finger handover (seed 002): two cameras, AHG-Net, approach filter, RRT-Connect")

__all__ = ["DEX_SPINE", "DexPerceptionSettings", "DexterousAhg", "DexterousAhgConfig", "default_config"]
