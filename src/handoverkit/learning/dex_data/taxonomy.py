"""The dexterous seed's five grasp taxonomies (its Fig. 8, after Feix et al.) for the project's 20-joint
hand (`sim/effectors/dexterous.py`: joint order thumb th_j0..3, then index, middle, ring, little, each
abduction + three flexions; positive flexion curls towards the palm).

Each taxonomy is an initial and a final joint vector: the hand closes from one to the other and every
finger stops where it meets the object (then squeezes). Finals lie past where an object would stop the
fingers, so the closing always ends in contact. Designed from the hand's kinematics: its thumb reaches
at most up to the tcp's height along the palm, so thumb and fingertips meet 1-2 cm in front of the tcp
(4-5 cm in front of the palm); the precision taxonomies curl the fingers hard to meet the thumb there.

- Parallel Extension (thumb adduction, precision): thumb beside the palm, fingers straight and flexed
  at the knuckles only, thumb pad against the finger pads, for flat objects.
- Pen Pinch (thumb abduction, precision): thumb and index tips; the other three stay curled away.
- Palmar Pinch (thumb abduction, precision): thumb against index and middle; ring and little curled.
- Precision Sphere (thumb abduction, precision): all five fingertips, spread, around a round object.
- Large Wrap (thumb abduction, power): thumb under, four fingers wrapped, the palm against the object.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError

_CURLED = (0.0, 1.5, 1.7, 1.3)  # a finger kept out of a pinch (the same in initial and final)


@dataclass(frozen=True, kw_only=True)
class Taxonomy:
    index: int  # the column of this taxonomy in the data set's arrays and the network's outputs
    name: str
    thumb: str  # "abduction" | "adduction"
    kind: str  # "precision" | "power"
    q_initial_rad: tuple[float, ...]  # 20 joints, in the hand's joint order
    q_final_rad: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.q_initial_rad) != 20 or len(self.q_final_rad) != 20:
            raise ConfigError(f"taxonomy {self.name!r} needs 20 initial and 20 final joints")

    @property
    def initial(self) -> NDArray[np.float64]:
        return np.array(self.q_initial_rad, float)

    @property
    def final(self) -> NDArray[np.float64]:
        return np.array(self.q_final_rad, float)


def _spread(flex: tuple[float, float, float], abd: tuple[float, float, float, float]) -> tuple[float, ...]:
    return tuple(v for a in abd for v in (a, *flex))


TAXONOMIES: tuple[Taxonomy, ...] = (
    Taxonomy(index=0, name="parallel-extension", thumb="adduction", kind="precision",
             q_initial_rad=(0.4, 0.0, 0.0, 0.0) + (0.0, 0.0, 0.0, 0.0) * 4,
             q_final_rad=(0.9, 1.1, 0.2, 0.9) + (0.0, 1.5, 0.3, 0.1) * 4),
    Taxonomy(index=1, name="pen-pinch", thumb="abduction", kind="precision",
             q_initial_rad=(1.3, 0.0, 0.0, 0.0) + (0.0, 0.3, 0.2, 0.1) + _CURLED * 3,
             q_final_rad=(1.5, 0.9, 0.4, 1.0) + (0.0, 1.5, 1.7, 0.9) + _CURLED * 3),
    Taxonomy(index=2, name="palmar-pinch", thumb="abduction", kind="precision",
             q_initial_rad=(1.4, 0.0, 0.0, 0.0) + (0.0, 0.3, 0.2, 0.1) * 2 + _CURLED * 2,
             q_final_rad=(1.6, 0.9, 0.4, 0.9) + (0.0, 1.5, 1.6, 0.8) * 2 + _CURLED * 2),
    Taxonomy(index=3, name="precision-sphere", thumb="abduction", kind="precision",
             q_initial_rad=(1.4, 0.0, 0.0, 0.0) + _spread((0.2, 0.2, 0.1), (0.3, 0.1, -0.1, -0.3)),
             q_final_rad=(1.7, 0.9, 0.6, 0.9) + _spread((1.5, 1.3, 0.8), (0.3, 0.1, -0.1, -0.3))),
    Taxonomy(index=4, name="large-wrap", thumb="abduction", kind="power",
             q_initial_rad=(1.2, 0.0, 0.0, 0.0) + (0.0, 0.1, 0.1, 0.0) * 4,
             q_final_rad=(1.7, 1.0, 1.0, 1.2) + (0.0, 1.57, 1.75, 1.4) * 4),
)
TAXONOMY_NAMES = tuple(t.name for t in TAXONOMIES)


def taxonomy(name: str) -> Taxonomy:
    for t in TAXONOMIES:
        if t.name == name:
            return t
    raise ConfigError(f"unknown grasp taxonomy {name!r}; accepted: {', '.join(TAXONOMY_NAMES)}")


__all__ = ["TAXONOMIES", "TAXONOMY_NAMES", "Taxonomy", "taxonomy"]
