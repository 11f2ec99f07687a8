"""The shipped leg classifier: gradient-boosted trees over leg_features.FEATURE_NAMES, read from a small
JSON file (trained on simulated scans by `scripts/train_leg_classifier.py`, which also writes the
sidecar with the command, the data and the metrics). numpy only.

File format "handoverkit-leg-gbdt/1": `features` (names, in order), `base_score` (log-odds),
`threshold` (probability above which a segment is a leg), `trees`: each a dict of equal-length lists
`feature` (-1 at a leaf), `threshold` (go left when x < threshold), `left`, `right`, `value` (leaf
log-odds increment, learning rate included).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.perception.leg_features import FEATURE_NAMES

FORMAT = "handoverkit-leg-gbdt/1"
DEFAULT_WEIGHTS = "leg_classifier.json"


@dataclass(frozen=True)
class _Tree:
    feature: NDArray[np.intp]
    threshold: NDArray[np.float64]
    left: NDArray[np.intp]
    right: NDArray[np.intp]
    value: NDArray[np.float64]

    def predict(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        node = np.zeros(len(X), dtype=np.intp)
        rows = np.arange(len(X))
        while True:
            f = self.feature[node]
            inner = f >= 0
            if not inner.any():
                return self.value[node]
            go_left = X[rows[inner], f[inner]] < self.threshold[node[inner]]
            node[inner] = np.where(go_left, self.left[node[inner]], self.right[node[inner]])


class LegClassifier:
    """P(leg) of segments from their feature rows."""

    def __init__(self, doc: dict) -> None:
        if doc.get("format") != FORMAT:
            raise ConfigError(f"a leg classifier file must have format {FORMAT!r}, got {doc.get('format')!r}")
        if list(doc.get("features", [])) != list(FEATURE_NAMES):
            raise ConfigError("the leg classifier file was trained on other features than leg_features.FEATURE_NAMES; "
                              "retrain it with scripts/train_leg_classifier.py")
        self.base_score = float(doc["base_score"])
        self.threshold = float(doc.get("threshold", 0.5))
        self.trees = [_Tree(np.asarray(t["feature"], dtype=np.intp), np.asarray(t["threshold"], dtype=float),
                            np.asarray(t["left"], dtype=np.intp), np.asarray(t["right"], dtype=np.intp),
                            np.asarray(t["value"], dtype=float)) for t in doc["trees"]]

    def decision(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        X = np.asarray(X, dtype=float).reshape(-1, len(FEATURE_NAMES))
        z = np.full(len(X), self.base_score)
        for t in self.trees:
            z += t.predict(X)
        return z

    def proba(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return 1.0 / (1.0 + np.exp(-np.clip(self.decision(X), -30, 30)))

    @classmethod
    def load(cls, path: str | Path | None = None) -> LegClassifier:
        """The file at `path`, or the shipped weights."""
        try:
            if path is None:
                text = resources.files("handoverkit.perception").joinpath("weights", DEFAULT_WEIGHTS).read_text()
            else:
                text = Path(path).read_text()
            return cls(json.loads(text))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            where = path or f"the shipped weights/{DEFAULT_WEIGHTS}"
            raise ConfigError(f"cannot read the leg classifier {where}: {' '.join(str(exc).split())}") from None


_DEFAULT: LegClassifier | None = None


def default_classifier() -> LegClassifier:
    """The shipped classifier, read once."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = LegClassifier.load()
    return _DEFAULT


__all__ = ["DEFAULT_WEIGHTS", "FORMAT", "LegClassifier", "default_classifier"]
