"""The Fed-HANet parallel-jaw handover (seed 001): `fed-hanet-fpp` and `fed-hanet-mv`.

    config.py      FedHANetConfig, FedHANetFPPConfig (the spine's phases nested), default_config(name)
    views.py       approach directions, view poses, fusion and re-projection, HANet inference
    perception.py  the offer in the fused cloud (MV), a wrist frame's points (FPP), the virtual camera
    grasp.py       the pixel's 6-DoF grasp that fits the jaws, the pre-grasp, the closed loop's step (pure)
    report.py      the seed's "no finger pinched" per episode
    strategy.py    FedHANetBase: what both modes share of the spine's strategy interface (plan, approach, close)
    fpp.py         FedHANetFPP: the wrist camera's tour of the five views, the closed-loop approach
    mv.py          FedHANetMV: the scene cameras' fused cloud re-projected to the five views
"""
from __future__ import annotations

from handoverkit.pipelines.fed_hanet.config import FED_SPINE, WEIGHTS, FedHANetConfig, FedHANetFPPConfig, default_config
from handoverkit.pipelines.fed_hanet.fpp import FedHANetFPP
from handoverkit.pipelines.fed_hanet.grasp import GraspChoice
from handoverkit.pipelines.fed_hanet.mv import FedHANetMV
from handoverkit.pipelines.fed_hanet.report import PINCH_FORCE_N, finger_pinch_report
from handoverkit.pipelines.registry import register_pipeline

register_pipeline(FedHANetFPP, FedHANetFPPConfig,
                  "Fed-HANet (seed 001), first-person: the wrist camera visits 5 directions, closed-loop approach")
register_pipeline(FedHANetMV, FedHANetConfig,
                  "Fed-HANet (seed 001), multi-view: 2 scene cameras fused, 5 re-projected views, narrow side")

__all__ = ["FED_SPINE", "PINCH_FORCE_N", "WEIGHTS", "FedHANetConfig", "FedHANetFPP", "FedHANetFPPConfig", "FedHANetMV",
           "GraspChoice", "default_config", "finger_pinch_report"]
