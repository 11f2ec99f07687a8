import numpy as np
import pytest

from handoverkit.learning.leg_classifier import best_threshold, binary_metrics, fit_gbdt, simulated_segments
from handoverkit.perception.leg_features import FEATURE_NAMES
from handoverkit.perception.leg_model import LegClassifier


def test_boosted_trees_learn_a_separable_rule_and_round_trip_as_a_file():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(2000, len(FEATURE_NAMES)))
    y = ((X[:, 1] > 0.3) & (X[:, 4] < 0.5)).astype(np.int8)
    doc = fit_gbdt(X, y, n_trees=40, depth=3)
    clf = LegClassifier(doc)
    p = clf.proba(X)
    assert binary_metrics(y, p, best_threshold(y, p))["f1"] > 0.95
    assert np.all((p > 0) & (p < 1))


@pytest.mark.sim
def test_simulated_scans_hold_legs_and_other_things():
    X, y, scene = simulated_segments(3, seed=5)
    assert X.shape[1] == len(FEATURE_NAMES) and len(X) == len(y) == len(scene)
    assert 0 < y.sum() < len(y)  # legs and clutter
    assert set(scene) <= {0, 1, 2} and np.all(np.isfinite(X))
