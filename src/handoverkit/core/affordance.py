"""Affordance label ids shared by the simulator, the segmenter, the pose estimator and the files
the CLI writes: the public UMD part-affordance order, so maps made here read like UMD's.

    0 background, 1 grasp, 2 cut, 3 scoop, 4 contain, 5 pound, 6 support, 7 wrap-grasp

"wrap-grasp" is the affordance seed's "wide-grasp" (containers and bottles taken around their body).
"""
from __future__ import annotations

from handoverkit.core.errors import ConfigError

UMD_AFFORDANCES: tuple[str, ...] = ("background", "grasp", "cut", "scoop", "contain", "pound", "support",
                                    "wrap-grasp")
AFFORDANCE_ID: dict[str, int] = {name: i for i, name in enumerate(UMD_AFFORDANCES)}
NUM_AFFORDANCE_CLASSES = len(UMD_AFFORDANCES)  # background included
# The robot-to-human seed's object categories, the classes of orientation learning.
R2H_CATEGORIES: tuple[str, ...] = ("bottle", "bowl", "cup", "hammer", "knife", "ladle", "mallet", "mug",
                                   "scissors", "scoop", "spatula", "spoon")


def affordance_id(name: str) -> int:
    """The UMD id of an affordance name ("wide-grasp" is accepted for "wrap-grasp")."""
    key = "wrap-grasp" if name == "wide-grasp" else name
    try:
        return AFFORDANCE_ID[key]
    except KeyError:
        raise ConfigError(f"unknown affordance {name!r}; accepted: {', '.join(UMD_AFFORDANCES[1:])}") from None


__all__ = ["AFFORDANCE_ID", "NUM_AFFORDANCE_CLASSES", "R2H_CATEGORIES", "UMD_AFFORDANCES", "affordance_id"]
