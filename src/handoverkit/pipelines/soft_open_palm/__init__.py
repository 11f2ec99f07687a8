"""The soft open-palm handover (seed 004) and its position-controlled pinch baseline.

    config.py      SoftHandoverConfig (the spine's phases nested in it), default_config()
    perception.py  the chain on each frame, the box in the world, its stability
    grasp.py       the grasp pose over the box, the baseline's pinch pose and pre-shape (pure)
    strategy.py    SoftOpenPalm, SoftBaselinePinch: the spine's strategy interface
"""
from __future__ import annotations

from handoverkit.pipelines.registry import register_pipeline
from handoverkit.pipelines.soft_open_palm.config import (
                  PREFERRED_CAMERAS,
                  SOFT_SPINE,
                  SoftHandoverConfig,
                  default_config,
)
from handoverkit.pipelines.soft_open_palm.strategy import SoftBaselinePinch, SoftOpenPalm

register_pipeline(SoftOpenPalm, SoftHandoverConfig,
                  "soft open palm (seed 004): MediaPipe hand plane, object box, impedance descent onto the palm")
register_pipeline(SoftBaselinePinch, SoftHandoverConfig,
                  "the soft seed's baseline: position-controlled pinch above the palm")

__all__ = ["PREFERRED_CAMERAS", "SOFT_SPINE", "SoftBaselinePinch", "SoftHandoverConfig", "SoftOpenPalm", "default_config"]
