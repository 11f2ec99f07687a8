import pytest

from handoverkit.bench.measure.receiver_laser import CATEGORIES, main, measure_receiver_laser
from handoverkit.core.errors import ConfigError

pytestmark = pytest.mark.sim


def test_small_run_covers_every_category_and_prints_a_table(capsys):
    res = measure_receiver_laser(scans=len(CATEGORIES), seed=2)
    assert res.categories == list(CATEGORIES)
    assert all(len(e) == len(CATEGORIES) for e in res.errors_m.values())
    assert res.hit_rate("robust", [0]) == 1.0  # no clutter: the receiver is always found
    lines = res.summary_lines()
    assert any(line.startswith("occluder (alone)") for line in lines) and any(line.startswith("all") for line in lines)
    with pytest.raises(ConfigError):
        measure_receiver_laser(scans=0)
    assert main(["--scans", "0"]) == 2
    assert "error: scans must be" in capsys.readouterr().err
