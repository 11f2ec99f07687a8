"""--set field=value on typed config dataclasses."""
import pytest

from handoverkit.core.errors import HandoverkitError
from handoverkit.core.overrides import apply_overrides
from handoverkit.pipelines.soft_open_palm import SoftHandoverConfig


def test_values_are_parsed_by_the_declared_type_and_nested_fields_by_dots():
    cfg = apply_overrides(SoftHandoverConfig(), ["force_threshold_n=4", "hand_search.window_px=300,200",
                                                 "camera=side", "stability.median_of=7", "segmenter=learned"])
    assert cfg.force_threshold_n == 4.0 and cfg.hand_search.window_px == (300, 200)
    assert cfg.camera == "side" and cfg.stability.median_of == 7 and cfg.segmenter == "learned"
    assert apply_overrides(SoftHandoverConfig(), ["camera=none"]).camera is None


@pytest.mark.parametrize("item, words", [
    ("nonsense", "field=value"),
    ("force_threshold=4", "unknown field 'force_threshold'"),
    ("force_threshold_n=strong", "takes a number"),
    ("force_threshold_n=nan", "finite"),
    ("force_threshold_n=-1", "must be positive"),
    ("segmenter=magic", "unknown segmenter"),
])
def test_bad_overrides_name_the_field_and_what_is_accepted(item, words):
    with pytest.raises(HandoverkitError, match=words):
        apply_overrides(SoftHandoverConfig(), [item])


def test_a_fixed_length_tuple_takes_exactly_its_values():
    from handoverkit.pipelines.dexterous import DexterousAhgConfig

    assert apply_overrides(DexterousAhgConfig(), ["search_point_m=0.5,0.1,1.0"]).search_point_m == (0.5, 0.1, 1.0)
    with pytest.raises(HandoverkitError, match="3 comma-separated values"):
        apply_overrides(DexterousAhgConfig(), ["search_point_m=0.1"])
