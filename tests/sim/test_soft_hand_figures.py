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
def test_the_figures_of_the_soft_hands_beside_the_published_one(capsys):
    script = _script()
    assert script.main(["soft-hand", "soft-hand-19", "soft-hand-iit"]) == 0
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in capsys.readouterr().out.splitlines()[2:]]
    assert [r[0] for r in rows] == ["soft-hand", "soft-hand-19", "soft-hand-iit", "Pisa/IIT SoftHand (its description)"]
    assert [int(r[1]) for r in rows] == [16, 19, 19, 19]  # the Pisa/IIT SoftHand's joint count
    thumb, index, middle, ring, little = (float(v) for v in rows[0][3].split(" / "))
    assert middle > index == ring > little and 8.0 < index < 11.0  # adult finger lengths, cm
    for r in rows[:3]:
        assert 0.0 < float(r[4]) < 1.0  # closing time, s
        assert float(r[5]) > 1.0 and int(r[6]) >= 2  # the 5 cm cylinder is squeezed by several links
    iit = rows[2]
    assert float(iit[7]) > 10.0 and int(iit[8]) >= 3  # the adaptive synergy also wraps a 2 cm cylinder
    assert rows[0][9] == "-" and float(iit[9]) > 5.0  # only the hands with a pinch synergy pinch
    published = [float(v.lstrip("<= ")) for v in rows[3][3].split(" / ")]
    assert all(abs(a - b) <= 0.3 for a, b in zip((float(v) for v in iit[3].split(" / ")), published))


def test_a_hand_that_is_not_soft_is_refused_in_one_line(capsys):
    assert _script().main(["parallel-jaw"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "soft-hand" in err and len(err.strip().splitlines()) == 1
