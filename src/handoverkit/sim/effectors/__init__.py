"""End-effector models; importing this package registers all of them."""
from handoverkit.sim.effectors import dexterous, parallel_jaw, soft, soft19, soft_iit  # noqa: F401  (they register)
from handoverkit.sim.effectors.base import EFFECTORS, EffectorKind, EffectorModel

__all__ = ["EFFECTORS", "EffectorKind", "EffectorModel"]
