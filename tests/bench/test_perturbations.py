"""Experiment perturbations (bench/perturbations.py): the soft seed's box-centre error, outside the pipeline."""
import numpy as np
import pytest

from handoverkit.bench.perturbations import shifted_box, with_center_error
from handoverkit.core.errors import ConfigError
from handoverkit.core.observations import OrientedBox
from handoverkit.pipelines import PIPELINES


def _box():
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # longest side along world y, shortest along -x
    return OrientedBox(center_m=np.array([0.5, 0.0, 1.0]), R_frame_box=R, extent_m=np.array([0.06, 0.03, 0.04]), frame="world")


def test_the_error_moves_the_centre_along_the_shortest_then_the_longest_side():
    moved = shifted_box(_box(), (0.01, 0.02))
    assert np.allclose(moved.center_m, [0.5 - 0.01, 0.02, 1.0])
    assert np.array_equal(moved.R_frame_box, _box().R_frame_box) and np.array_equal(moved.extent_m, _box().extent_m)
    assert np.array_equal(shifted_box(_box(), (0.0, 0.0)).center_m, _box().center_m)


def test_the_perturbed_strategy_plans_from_the_moved_box_and_the_pipeline_stays_as_it_was():
    entry = PIPELINES.get("soft-open-palm")
    assert with_center_error(entry, (0.0, 0.0)) is entry
    moved = with_center_error(entry, (0.01, 0.0))
    assert moved.name == entry.name and moved.config is entry.config and issubclass(moved.strategy, entry.strategy)
    strategy = moved.strategy(entry.default_config())

    class _Seen:
        box, last_failure, last_perception = _box(), "box found, not yet stable", None

        def update(self, frame):
            return True

    class _Robot:
        def camera(self, name):
            return type("C", (), {"read": staticmethod(lambda: None)})()

    strategy.seen, strategy.camera = _Seen(), "side"
    assert strategy.observe(_Robot(), None) is True
    assert np.allclose(strategy.box.center_m, [0.49, 0.0, 1.0])
    plain = entry.strategy(entry.default_config())
    plain.seen, plain.camera = _Seen(), "side"
    plain.observe(_Robot(), None)
    assert np.allclose(plain.box.center_m, [0.5, 0.0, 1.0])


def test_only_a_soft_pipeline_takes_a_box_centre_error():
    with pytest.raises(ConfigError, match="soft pipelines"):
        with_center_error(PIPELINES.get("r2h-rule"), (0.01, 0.0))
