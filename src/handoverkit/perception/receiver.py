"""The receiver from one laser scan, by the rule a `ReceiverFilterConfig` names: "learned" (leg
classifier and tracker, perception/person_receiver.py), "robust" or the seed's "nearest"
(perception/receiver_laser.py)."""
from __future__ import annotations

from handoverkit.core.scan import LaserScan
from handoverkit.perception.person_receiver import estimate_receiver_learned
from handoverkit.perception.receiver_laser import (
    ReceiverEstimate,
    ReceiverFilterConfig,
    ReceiverRegion,
    estimate_receiver_nearest,
    estimate_receiver_robust,
)


def estimate_receiver(scan: LaserScan, config: ReceiverFilterConfig | None = None, *,
                      expected_region: ReceiverRegion | None = None) -> ReceiverEstimate:
    """The receiver's world x, y from one scan; PerceptionError when no person is in the window.

    `config.method` picks the rule ("learned" by default, "robust", "nearest" for the seed's);
    `expected_region` ("learned" and "robust") prefers the person nearest that world region.
    """
    config = config or ReceiverFilterConfig()
    if config.method == "nearest":
        return estimate_receiver_nearest(scan, config)
    if config.method == "learned":
        return estimate_receiver_learned(scan, config, expected_region)
    return estimate_receiver_robust(scan, config, expected_region)


__all__ = ["estimate_receiver"]
