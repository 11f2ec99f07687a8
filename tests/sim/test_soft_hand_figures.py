import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "soft_hand_figures.py"


def _script():
    spec = importlib.util.spec_from_file_location("soft_hand_figures", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.sim
def test_the_figures_of_both_soft_hands(capsys):
    script = _script()
    assert script.main(["soft-hand", "soft-hand-19"]) == 0
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines()[2:]]
    assert [r[0] for r in rows] == ["| soft-hand", "| soft-hand-19"]
    assert [int(r[1]) for r in rows] == [16, 19]  # soft-hand-19: the Pisa/IIT SoftHand's joint count
    thumb, index, middle, ring, little = (float(v) for v in rows[0][3].split(" / "))
    assert middle > index == ring > little and 8.0 < index < 11.0  # adult finger lengths, cm
    for r in rows:
        assert 0.0 < float(r[4]) < 1.0  # closing time, s
        assert float(r[5]) > 1.0 and int(r[6].rstrip(" |")) >= 2  # the cylinder is squeezed by several links


def test_a_hand_that_is_not_soft_is_refused_in_one_line(capsys):
    assert _script().main(["parallel-jaw"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "soft-hand" in err and len(err.strip().splitlines()) == 1
