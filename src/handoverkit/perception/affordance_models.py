"""Labelled model point clouds of the robot-to-human objects, and the source clouds the affordance
seed's ICP starts from (000, III-B).

The file `weights/affordance_models.npz` is made by `scripts/make_affordance_models.py` from the
simulator's part geometry (surface samples of every visible part, each point labelled with its
part's UMD affordance id, see `handoverkit.core.affordance`); this module only reads it, so the
pipeline never imports the simulator. Every cloud is in its object's frame: tools lie along x
with the handle at -x, vessels stand with their opening at +z.

Besides one cloud per object the file names the seed's source clouds:

- rule-based method, two sources: `rule:grasp`, a generic tool (a handle at -x, a flat utility
  part at +x; the utility points carry `GENERIC_UTILITY_LABEL` until `select_source` relabels them
  with the affordance actually seen) and `rule:container`, a generic cup (the paper cup);
- observation-based method, seven sources, one per affordance combination the segmenter can
  detect (`OBSERVATION_COMBINATIONS`), each the cloud of one representative object.
"""
from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import NUM_AFFORDANCE_CLASSES
from handoverkit.core.errors import ConfigError

FORMAT = "handoverkit-affordance-models/1"
DEFAULT_MODELS_PATH = Path(__file__).resolve().parent / "weights" / "affordance_models.npz"
# The generic tool's utility part, before it takes the affordance the segmenter saw (cut).
GENERIC_UTILITY_LABEL = 2
RULE_SOURCES = ("rule:grasp", "rule:container")
# The seven affordance combinations of the observation-based method: (name, the UMD ids present,
# the representative object whose cloud is the source). Ids: 1 grasp, 2 cut, 3 scoop, 4 contain,
# 5 pound, 6 support, 7 wrap-grasp. Order breaks ties in `select_source` (a ladle, grasp + scoop
# + contain, is as near grasp+scoop as grasp+contain; its utility is the scoop).
OBSERVATION_COMBINATIONS: tuple[tuple[str, frozenset[int], str], ...] = (
    ("grasp+cut", frozenset({1, 2}), "knife"),  # knife, scissors
    ("grasp+scoop", frozenset({1, 3}), "spoon"),  # spoon, scoop, ladle (grasp+scoop+contain)
    ("grasp+pound", frozenset({1, 5}), "hammer"),  # hammer, mallet
    ("grasp+support", frozenset({1, 6}), "spatula"),
    ("grasp+contain", frozenset({1, 4}), "mug"),
    ("wrap-grasp+contain", frozenset({4, 7}), "paper-cup"),  # cups, bowl
    ("wrap-grasp", frozenset({1, 7}), "bottle"),  # the bottle: wrap-grasp body, grasp neck and cap
)
OBSERVATION_SOURCES = tuple(f"observation:{name}" for name, _, _ in OBSERVATION_COMBINATIONS)


@dataclass(frozen=True, kw_only=True)
class LabelledCloud:
    """Surface points of one object model with a UMD affordance id per point, in the object frame."""

    points_m: NDArray[np.float64]  # N x 3, object frame
    normals: NDArray[np.float64]  # N x 3 unit outward normals, object frame
    labels: NDArray[np.uint8]  # N affordance ids (1..7)
    name: str  # the object (or generic cloud) the points come from
    category: str  # one of R2H_CATEGORIES, or "generic"

    def __post_init__(self) -> None:
        p, n, lab = np.asarray(self.points_m), np.asarray(self.normals), np.asarray(self.labels)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.all(np.isfinite(p)):
            raise ConfigError(f"cloud {self.name!r}: points_m must be N x 3 finite values (N >= 1), got shape {p.shape}")
        if n.shape != p.shape or not np.all(np.isfinite(n)):
            raise ConfigError(f"cloud {self.name!r}: normals must match points_m's shape {p.shape}, got {n.shape}")
        if lab.shape != (len(p),) or lab.min() < 1 or lab.max() >= NUM_AFFORDANCE_CLASSES:
            raise ConfigError(f"cloud {self.name!r}: labels must be {len(p)} affordance ids in 1..{NUM_AFFORDANCE_CLASSES - 1}")

    @property
    def label_set(self) -> frozenset[int]:
        return frozenset(int(v) for v in np.unique(self.labels))

    def relabelled(self, old: int, new: int) -> LabelledCloud:
        """The same cloud with affordance `old` renamed `new` (the generic tool's utility part)."""
        labels = np.where(self.labels == old, new, self.labels).astype(np.uint8)
        return LabelledCloud(points_m=self.points_m, normals=self.normals, labels=labels, name=self.name,
                             category=self.category)


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    out: NDArray[np.float64] = v / np.where(n > 0, n, 1.0)
    return out


def _corrupt(path: Path, why: str) -> ConfigError:
    return ConfigError(f"{path}: not a valid affordance model file ({why}); "
                       f"remake it with `python scripts/make_affordance_models.py`")


def load_affordance_models(path: str | Path = DEFAULT_MODELS_PATH) -> dict[str, LabelledCloud]:
    """Every cloud of the file by name (objects, generic clouds), plus the seed's sources under
    their keys (`RULE_SOURCES`, `OBSERVATION_SOURCES`)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"no affordance model file at {path}; make it with `python scripts/make_affordance_models.py`")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise _corrupt(path, f"cannot be read as .npz: {exc}") from None
    try:
        meta = json.loads(bytes(arrays["meta"]).decode())
    except (KeyError, ValueError, UnicodeDecodeError):
        raise _corrupt(path, "no readable 'meta' entry") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise _corrupt(path, f"format is not {FORMAT!r}")
    clouds: dict[str, LabelledCloud] = {}
    try:
        for name, category in meta["clouds"].items():
            clouds[name] = LabelledCloud(
                points_m=arrays[f"{name}/points_m"].astype(np.float64),
                normals=_unit(arrays[f"{name}/normals"].astype(np.float64)),
                labels=arrays[f"{name}/labels"].astype(np.uint8), name=name, category=category)
        for key, name in meta["sources"].items():
            clouds[key] = clouds[name]
    except KeyError as exc:
        raise _corrupt(path, f"missing entry {exc}") from None
    except (ConfigError, TypeError, AttributeError) as exc:
        raise _corrupt(path, str(exc)) from None
    missing = [k for k in (*RULE_SOURCES, *OBSERVATION_SOURCES) if k not in clouds]
    if missing:
        raise _corrupt(path, f"sources missing: {', '.join(missing)}")
    return clouds


def save_affordance_models(path: str | Path, clouds: dict[str, LabelledCloud], sources: dict[str, str]) -> None:
    """Write `clouds` (by name) and the source keys (key -> cloud name) as `load_affordance_models` reads them."""
    arrays: dict[str, NDArray] = {}
    for name, c in clouds.items():
        arrays[f"{name}/points_m"] = c.points_m.astype(np.float32)
        # Unit normals to 1/127: plenty for ICP weighting and visualisation, a quarter of float32's bytes.
        arrays[f"{name}/normals"] = np.round(np.clip(c.normals, -1, 1) * 127).astype(np.int8)
        arrays[f"{name}/labels"] = c.labels.astype(np.uint8)
    meta = {"format": FORMAT, "clouds": {n: c.category for n, c in clouds.items()}, "sources": dict(sources)}
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez_compressed(Path(path), **arrays)


__all__ = ["DEFAULT_MODELS_PATH", "FORMAT", "GENERIC_UTILITY_LABEL", "OBSERVATION_COMBINATIONS", "OBSERVATION_SOURCES",
           "RULE_SOURCES", "LabelledCloud", "load_affordance_models", "save_affordance_models"]
