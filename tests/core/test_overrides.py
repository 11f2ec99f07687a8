"""--set field=value on typed config dataclasses."""
import pytest

from handoverkit.core.errors import HandoverkitError
from handoverkit.core.overrides import apply_overrides
from handoverkit.pipelines.soft_open_palm import SoftHandoverConfig


def test_values_are_parsed_by_the_declared_type_and_nested_fields_by_dots():
    cfg = apply_overrides(SoftHandoverConfig(), ["force_threshold_n=4", "center_error_m=0.01,-0.02",
                                                 "camera=side", "stability.median_of=7", "segmenter=learned"])
    assert cfg.force_threshold_n == 4.0 and cfg.center_error_m == (0.01, -0.02)
    assert cfg.camera == "side" and cfg.stability.median_of == 7 and cfg.segmenter == "learned"
    assert apply_overrides(SoftHandoverConfig(), ["camera=none"]).camera is None


@pytest.mark.parametrize("item, words", [
    ("nonsense", "field=value"),
    ("force_threshold=4", "unknown field 'force_threshold'"),
    ("force_threshold_n=strong", "takes a number"),
    ("force_threshold_n=nan", "finite"),
    ("center_error_m=0.1", "2 comma-separated values"),
    ("force_threshold_n=-1", "must be positive"),
    ("segmenter=magic", "unknown segmenter"),
])
def test_bad_overrides_name_the_field_and_what_is_accepted(item, words):
    with pytest.raises(HandoverkitError, match=words):
        apply_overrides(SoftHandoverConfig(), [item])
