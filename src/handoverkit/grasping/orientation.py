"""Handover orientations from affordances (the affordance seed, 000, III-A): the object's target
orientation in the giver's frame (x towards the receiver, z up; `GiverFrame`, built from the
laser scan in `perception.receiver_laser`), as a (w, x, y, z) quaternion R_giver_object.

Object frames (as the simulator's objects and `perception.affordance_models`): tools lie along
x with the handle at -x and the utility part at +x; vessels stand with their opening at +z.

- Rule-based (the seed's "single if statement"): a grasp affordance seen means a handle: the
  handle goes towards the receiver (object -x along giver +x) with the object level (its z up).
  Wrap-grasp or contain means a vessel: upright, opening up. A mug (grasp and contain) and a
  ladle (grasp, scoop, contain) get both: upright with the handle towards the receiver. A
  bottle's grasp (its neck and cap) is no handle: with wrap-grasp seen the object is a vessel
  only. With the handle at -x every rule comes out as the same rotation (a half turn about z);
  what differs is what `orientation_satisfies_rule` checks.
- Observation-based: per class one orientation from observed human handovers, looked up by
  1-nearest neighbour on the one-hot vector of affordances seen (`ObservationOrientation`). The
  seed's (`median_quaternion`, the default) minimises the sum of Hartley et al.'s distances
  min(|q - q_i|, |q + q_i|), Nelder-Mead from 50 random starts: a geometric median, which a few
  odd handovers do not drag. The seed calls it a mean; `mean_quaternion` is the least-squares
  one (Markley et al.'s eigenvector average), kept as `method="mean"` for comparison.
  Classes with the same affordances (hammer and mallet, knife and scissors, scoop and spoon, bowl
  and cup) tie; the first class of the file (sorted names) wins, as a 1-NN would.
- Random baseline: uniform on SO(3).
"""
from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from handoverkit.core.affordance import NUM_AFFORDANCE_CLASSES, R2H_CATEGORIES
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import quat_normalize, quat_to_matrix
from handoverkit.perception.receiver_laser import GiverFrame, giver_frame

ORIENTATIONS_FORMAT = "handoverkit-orientations/1"
DEFAULT_ORIENTATIONS_PATH = Path(__file__).resolve().parent / "data" / "orientations.json"
# What the seed's segmenter finds on each category's object (the simulator's part labels; a test
# checks this table against sim/objects.py). Ids: 1 grasp, 2 cut, 3 scoop, 4 contain, 5 pound,
# 6 support, 7 wrap-grasp.
CATEGORY_AFFORDANCES: dict[str, frozenset[int]] = {
    "bottle": frozenset({1, 7}), "bowl": frozenset({4, 7}), "cup": frozenset({4, 7}), "hammer": frozenset({1, 5}),
    "knife": frozenset({1, 2}), "ladle": frozenset({1, 3, 4}), "mallet": frozenset({1, 5}), "mug": frozenset({1, 4}),
    "scissors": frozenset({1, 2}), "scoop": frozenset({1, 3}), "spatula": frozenset({1, 6}), "spoon": frozenset({1, 3}),
}
assert set(CATEGORY_AFFORDANCES) == set(R2H_CATEGORIES)
RULE_TOLERANCE_DEG = 45.0  # the judge's 'correct orientation': handle within 45 deg of the receiver direction, opening within 45 deg of up
_HALF_TURN_Z = np.array([0.0, 0.0, 0.0, 1.0])  # R_giver_object taking object -x onto giver +x, z kept up


def _ids(labels: Iterable[int]) -> set[int]:
    return {int(v) for v in labels if 1 <= int(v) < NUM_AFFORDANCE_CLASSES}


def rule_checks(labels_present: Iterable[int]) -> tuple[bool, bool]:
    """(handle towards the receiver, upright) : which constraints the rule-based method sets for
    these affordances. Neither seen (a utility alone): the handle rule, the utility away from the receiver."""
    seen = _ids(labels_present)
    upright = 4 in seen or 7 in seen
    handle = (1 in seen and 7 not in seen) or not upright
    return handle, upright


def rule_orientation(labels_present: Iterable[int]) -> NDArray[np.float64]:
    """The rule-based target orientation R_giver_object (w, x, y, z) for the affordances seen.

    Every rule gives the same half turn about z (see the module docstring): a handle at -x turned
    towards the receiver, z up for level tools and upright vessels alike; `rule_checks` says
    which of the two the affordances ask for."""
    del labels_present  # the same rotation for every rule; kept as the seed's interface
    return _HALF_TURN_Z.copy()


def _angle_deg(a: NDArray, b: NDArray) -> float:
    return math.degrees(math.acos(float(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))))


def orientation_satisfies_rule(category_or_labels: str | Iterable[int], R_giver_object: NDArray,
                               tol_deg: float = RULE_TOLERANCE_DEG) -> bool:
    """Whether an orientation (3x3, or a (w, x, y, z) quaternion) is what the rule asks within
    `tol_deg`: the handle (object -x) within tol of giver +x, and/or the opening (object +z) within tol of up."""
    if isinstance(category_or_labels, str):
        if category_or_labels not in CATEGORY_AFFORDANCES:
            raise ConfigError(f"unknown category {category_or_labels!r}; accepted: {', '.join(R2H_CATEGORIES)}")
        labels: Iterable[int] = CATEGORY_AFFORDANCES[category_or_labels]
    else:
        labels = category_or_labels
    R = np.asarray(R_giver_object, dtype=float)
    R = quat_to_matrix(R) if R.shape == (4,) else R
    if R.shape != (3, 3):
        raise ConfigError(f"R_giver_object must be a 3x3 rotation or a (w, x, y, z) quaternion, got shape {R.shape}")
    handle, upright = rule_checks(labels)
    ok = True
    if handle:
        ok &= _angle_deg(-R[:, 0], np.array([1.0, 0, 0])) <= tol_deg
    if upright:
        ok &= _angle_deg(R[:, 2], np.array([0, 0, 1.0])) <= tol_deg
    return bool(ok)


def quaternion_distance(q: NDArray, quats: NDArray) -> NDArray[np.float64]:
    """Hartley et al.'s chordal distance min(|q - q_i|, |q + q_i|) to each row of `quats` (q ~ -q)."""
    q, Q = np.asarray(q, dtype=float), np.atleast_2d(np.asarray(quats, dtype=float))
    d: NDArray[np.float64] = np.minimum(np.linalg.norm(Q - q, axis=1), np.linalg.norm(Q + q, axis=1))
    return d


def _unit_rows(quats: NDArray) -> NDArray[np.float64]:
    Q = np.asarray(quats, dtype=float)
    if Q.ndim != 2 or Q.shape[1] != 4 or len(Q) == 0 or not np.all(np.isfinite(Q)):
        raise ConfigError(f"need N x 4 finite quaternions (N >= 1), got shape {Q.shape}")
    norms = np.linalg.norm(Q, axis=1)
    if norms.min() < 1e-9:
        raise ConfigError("a quaternion of zero length has no orientation")
    return Q / norms[:, None]


def _canonical(q: NDArray) -> NDArray[np.float64]:
    q = quat_normalize(np.asarray(q, dtype=float))
    return q if q[0] >= 0 else -q


def median_quaternion(quats: NDArray, restarts: int = 50, seed: int = 0) -> NDArray[np.float64]:
    """The seed's class orientation: argmin over unit q of the SUM of `quaternion_distance` to the
    observations (N x 4, one consistent order), Nelder-Mead from `restarts` random unit quaternions,
    the best kept; normalised, first entry >= 0."""
    Q = _unit_rows(quats)
    if restarts < 1:
        raise ConfigError(f"restarts must be at least 1, got {restarts}")

    def total(x: NDArray) -> float:
        n = np.linalg.norm(x)
        return float(quaternion_distance(x / n, Q).sum()) if n > 1e-12 else float("inf")

    rng = np.random.default_rng(seed)
    best_q, best_f = Q[0], math.inf
    for _ in range(restarts):
        x0 = rng.normal(size=4)  # a uniform start on the unit sphere, as the seed's "valid quaternion"
        # Tighter than scipy's defaults (1e-4): the sum has kinks at the observations, where the
        # default simplex can stop a few tenths of a degree short.
        res = minimize(total, x0 / np.linalg.norm(x0), method="Nelder-Mead",
                       options={"xatol": 1e-7, "fatol": 1e-10, "maxiter": 4000})
        if res.fun < best_f:
            best_f, best_q = float(res.fun), res.x / np.linalg.norm(res.x)
    return _canonical(best_q)


def mean_quaternion(quats: NDArray, restarts: int = 50, seed: int = 0) -> NDArray[np.float64]:
    """The least-squares average (Markley et al. 2007): the unit q maximising sum (q . q_i)^2, the
    principal eigenvector of sum q_i q_i^T; q and -q count alike. Closed form: `restarts` and
    `seed` are accepted only so that every method takes the same arguments."""
    del restarts, seed
    Q = _unit_rows(quats)
    _, vectors = np.linalg.eigh(Q.T @ Q)
    return _canonical(vectors[:, -1])


# How a class's observations become its one orientation (`orientation learn --method`).
ORIENTATION_METHODS = {"median": median_quaternion, "mean": mean_quaternion}
DEFAULT_METHOD = "median"


def class_orientation(quats: NDArray, method: str = DEFAULT_METHOD, restarts: int = 50, seed: int = 0
                      ) -> NDArray[np.float64]:
    """One class's orientation (w, x, y, z) from its observed quaternions by `method`."""
    if method not in ORIENTATION_METHODS:
        raise ConfigError(f"unknown orientation method {method!r}; accepted: {', '.join(ORIENTATION_METHODS)}")
    return ORIENTATION_METHODS[method](quats, restarts=restarts, seed=seed)


def affordance_onehot(labels_present: Iterable[int]) -> NDArray[np.float64]:
    """The seed's one-hot (multi-hot) affordance vector: entry k-1 is 1 when id k (1..7) is present."""
    v = np.zeros(NUM_AFFORDANCE_CLASSES - 1)
    for i in _ids(labels_present):
        v[i - 1] = 1.0
    return v


@dataclass(frozen=True, kw_only=True)
class ObservationOrientation:
    """Learned handover orientations per class, looked up by 1-NN on the affordance one-hot."""

    classes: tuple[str, ...]
    quats_wxyz: NDArray[np.float64]  # K x 4, R_giver_object per class
    onehots: NDArray[np.float64]  # K x 7
    n_observations: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        k = len(self.classes)
        if k == 0 or np.shape(self.quats_wxyz) != (k, 4) or np.shape(self.onehots) != (k, NUM_AFFORDANCE_CLASSES - 1):
            raise ConfigError(f"need at least one class with a quaternion and a {NUM_AFFORDANCE_CLASSES - 1}-vector each")

    @staticmethod
    def from_document(doc: dict, source: str = "orientation document") -> ObservationOrientation:
        if not isinstance(doc, dict) or doc.get("format") != ORIENTATIONS_FORMAT or not isinstance(doc.get("classes"), dict):
            raise ConfigError(f"{source}: not a {ORIENTATIONS_FORMAT!r} document (see grasping/orientation_data.py)")
        try:
            names = sorted(doc["classes"])
            quats = np.array([[float(v) for v in doc["classes"][n]["quat_wxyz"]] for n in names])
            onehots = np.array([affordance_onehot(doc["classes"][n]["affordances"]) for n in names])
            counts = tuple(int(doc["classes"][n].get("n_observations", 0)) for n in names)
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{source}: a class entry lacks or mangles {exc}") from None
        if quats.shape != (len(names), 4) or not np.all(np.isfinite(quats)) or np.any(np.linalg.norm(quats, axis=1) < 1e-9):
            raise ConfigError(f"{source}: every class needs a finite, non-zero quat_wxyz of 4 numbers")
        return ObservationOrientation(classes=tuple(names), quats_wxyz=quats / np.linalg.norm(quats, axis=1, keepdims=True),
                                      onehots=onehots, n_observations=counts)

    @staticmethod
    def from_file(path: str | Path = DEFAULT_ORIENTATIONS_PATH) -> ObservationOrientation:
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read the orientation file ({exc.strerror or exc})") from None
        except ValueError as exc:
            raise ConfigError(f"{path}: not JSON ({exc})") from None
        return ObservationOrientation.from_document(doc, str(path))

    def nearest_class(self, labels_present: Iterable[int]) -> str:
        d = np.linalg.norm(self.onehots - affordance_onehot(labels_present), axis=1)
        return self.classes[int(np.argmin(d))]  # argmin: the first of equally near classes

    def orientation(self, labels_present: Iterable[int]) -> NDArray[np.float64]:
        """The nearest class's orientation R_giver_object (w, x, y, z)."""
        return self.quats_wxyz[self.classes.index(self.nearest_class(labels_present))].copy()


def random_orientation(rng: np.random.Generator) -> NDArray[np.float64]:
    """The seed's random baseline: a uniformly distributed rotation (a normalised 4-D Gaussian), w >= 0."""
    q = quat_normalize(rng.normal(size=4))
    return q if q[0] >= 0 else -q


__all__ = ["CATEGORY_AFFORDANCES", "DEFAULT_METHOD", "DEFAULT_ORIENTATIONS_PATH", "ORIENTATIONS_FORMAT", "ORIENTATION_METHODS",
           "RULE_TOLERANCE_DEG", "GiverFrame", "ObservationOrientation", "affordance_onehot", "class_orientation",
           "giver_frame", "mean_quaternion", "median_quaternion", "orientation_satisfies_rule", "quaternion_distance",
           "random_orientation", "rule_checks", "rule_orientation"]
