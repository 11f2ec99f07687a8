"""fed-train and fed-compare (seed 001 Fig. 4 and Table III) on toy data; the geometric baseline."""
import json
import subprocess
import sys

import numpy as np
import pytest

from handoverkit.bench.experiments import OFFLINE_EXPERIMENTS
from handoverkit.bench.experiments import fed as ef
from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet.model import HANetConfig, build_hanet, save_hanet
from handoverkit.learning.hanet.toy import make_toy_sites


@pytest.fixture(autouse=True)
def _one_torch_thread():
    import torch

    torch.set_num_threads(1)


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    return make_toy_sites(tmp_path_factory.mktemp("toy"), count=6, test_count=4, size_px=(24, 32))


def test_import_has_no_side_effects():
    code = ("import sys, handoverkit.bench.experiments.fed; "
            "bad = [m for m in ('torch', 'flwr', 'matplotlib') if m in sys.modules]; assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)


def _scene(hand: bool):
    """A table at 0.6 m, a 30 x 8 px box 5 cm in front of it, a skin-coloured hand over its left end."""
    h, w = 60, 80
    rgb = np.full((h, w, 3), (40, 90, 160), np.uint8)
    depth = np.full((h, w), 0.6, np.float32)
    rgb[26:34, 20:50] = (60, 160, 60)
    depth[26:34, 20:50] = 0.55
    if hand:
        rgb[22:38, 14:26] = (224, 172, 150)  # Cr ~ 155, Cb ~ 112: inside the skin cluster
        depth[22:38, 14:26] = 0.53
    return rgb, depth


def test_geometric_grasp_is_the_object_end_away_from_the_hand():
    k, v, u = ef.geometric_grasp(*_scene(hand=True))
    assert 26 <= v < 34 and 40 <= u < 50  # the box's right end, far from the hand
    assert (0.0, 45.0, 90.0, -45.0)[k] == 90.0  # jaws close across the box's narrow (vertical) side
    k, v, u = ef.geometric_grasp(*_scene(hand=False))
    assert 26 <= v < 34 and 20 <= u < 50
    assert ef.geometric_grasp(np.zeros((20, 20, 3), np.uint8), np.zeros((20, 20), np.float32)) is None


def _fake_fed(out, sites, tests, rounds, epochs, depth_only=False):
    base = 0.2 if depth_only else 0.4
    return [{"round": r, "test_set": str(t), "success": min(1.0, base + 0.1 * r), "loss": 0.1}
            for r in range(rounds + 1) for t in tests]


def test_fed_train_writes_report_and_figure(toy, tmp_path, monkeypatch):
    monkeypatch.setattr(ef, "_fed", _fake_fed)  # Flower itself is covered by the federated tests
    r = ef.fed_train(out=tmp_path, rounds=2, epochs=1, sites=toy["train"], tests=toy["test"])
    assert set(r["final"]) == {"Fed-HANet (1E x 2R)", "Fed-HANet (2E x 1R)", "Fed-HANet-Depth", "Centralised",
                               *(f"Finetune-{a}-{b}-{c}" for a, b, c in
                                 ((1, 2, 3), (1, 3, 2), (2, 1, 3), (2, 3, 1), (3, 1, 2), (3, 2, 1)))}
    assert r["final"]["Fed-HANet (1E x 2R)"]["mixed"] == pytest.approx(0.6)
    assert [x for x, _ in r["curves"]["Fed-HANet (2E x 1R)"]] == [0, 2]  # epochs per client
    assert [x for x, _ in r["curves"]["Centralised"]] == [1, 2]
    report = (tmp_path / "report.md").read_text()
    assert "| Finetune-2-3-1 |" in report and "seed: 22.92 % (2-1-3) to 83.33 % (2-3-1)" in report
    assert (tmp_path / "fig4.png").stat().st_size > 1000
    assert json.loads((tmp_path / "results.json").read_text())["rounds"] == 2


def test_fed_compare_table(toy, tmp_path, capsys):
    path = save_hanet(tmp_path / "m.pt", build_hanet(HANetConfig(backbone="micro")))
    assert OFFLINE_EXPERIMENTS.get("fed-compare").run(["--out", str(tmp_path / "rep"), "--model", f"Micro={path}",
                    "--tests", ",".join(map(str, toy["test"]))]) == 0
    table = (tmp_path / "rep" / "table3.md").read_text()
    assert "| Micro |" in table and "| Geometric (farthest from hand) |" in table
    res = json.loads((tmp_path / "rep" / "table3.json").read_text())
    assert 0.0 <= res["final"]["Micro"]["mixed"] <= 1.0
    assert "Micro" in capsys.readouterr().out


def test_bad_arguments():
    with pytest.raises(ConfigError, match="rounds and epochs"):
        ef.fed_train(out="unused", rounds=0, epochs=1)
    with pytest.raises(ConfigError, match="NAME=REF"):
        OFFLINE_EXPERIMENTS.get("fed-compare").run(["--out", "x", "--model", "justaname"])
    with pytest.raises(ConfigError, match="no complete HANet data"):
        ef.site_dir("office", roots=["/nonexistent"])
