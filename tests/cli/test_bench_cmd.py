"""`handoverkit bench --set`: checked before any episode (shown with --list, which runs none), a
bad one is one line with exit status 2, and the default folder is named after the settings."""
import shutil

import pytest

from handoverkit.cli.main import main
from handoverkit.grasping.orientation import DEFAULT_ORIENTATIONS_PATH


def test_bench_list_with_a_user_orientation_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    shutil.copy(DEFAULT_ORIENTATIONS_PATH, tmp_path / "mine.json")
    args = ["bench", "--list", "--pipelines", "r2h-observation,r2h-rule", "--seeds", "1"]
    assert main([*args, "--set", "orientations=mine.json"]) == 0
    out = capsys.readouterr().out
    assert "runs/bench/smoke-orientations-mine.json/episodes.jsonl" in out
    assert "r2h-observation robot-to-human/hammer/receiver-ahead seed 0" in out and "r2h-rule" in out
    assert main([*args, "--set", "r2h-observation:orientations=mine.json"]) == 0
    assert "runs/bench/smoke-r2h-observation-orientations-mine.json/" in capsys.readouterr().out


@pytest.mark.parametrize("setting, expected", [
    ("orientations=broken.json", "broken.json: not JSON"),
    ("orientations=nowhere.json", "nowhere.json: cannot read the orientation file"),
    ("bogus=1", "has a field 'bogus'; accepted: "),
    ("r2h-rule:bogus=1", "r2h-rule: unknown field 'bogus' of RobotToHumanConfig; accepted: "),
])
def test_a_bad_bench_setting_is_one_line_before_any_episode(setting, expected, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "broken.json").write_text("{")
    monkeypatch.setattr("handoverkit.bench.batch.run_batch", lambda *a, **k: pytest.fail("an episode ran"))
    assert main(["bench", "--pipelines", "r2h-observation,r2h-rule", "--set", setting]) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and len(err.splitlines()) == 1
    assert not (tmp_path / "runs").exists()


def test_the_fault_suite_takes_no_settings(capsys):
    assert main(["bench", "--faults", "--list", "--set", "lift_m=0.1"]) == 2
    assert "--faults" in capsys.readouterr().err


def test_bench_stamps_its_settings_and_refuses_to_resume_under_others(tmp_path, monkeypatch, capsys, fake_batch):
    """The batch runner is replaced by one that returns a made-up outcome per job (no episode)."""
    import json

    monkeypatch.chdir(tmp_path)
    shutil.copy(DEFAULT_ORIENTATIONS_PATH, tmp_path / "mine.json")
    jobs = fake_batch
    args = ["bench", "--pipelines", "r2h-observation", "--seeds", "1", "--out", "out"]
    assert main([*args, "--set", "orientations=mine.json"]) == 0
    assert [j.overrides for j in jobs] == [("orientations=mine.json",)]
    [line] = (tmp_path / "out" / "episodes.jsonl").read_text().splitlines()
    assert json.loads(line)["metrics"]["bench_settings"] == ["orientations=mine.json"]
    assert main([*args, "--resume", "--set", "orientations=mine.json"]) == 0 and len(jobs) == 1  # nothing left
    capsys.readouterr()
    assert main([*args, "--resume"]) == 2  # the same folder without the setting: refused, not mixed
    err = capsys.readouterr().err.strip()
    assert "run with --set orientations=mine.json, not with no --set: use another --out" in err
    assert len(err.splitlines()) == 1


def test_bench_list_says_the_parts_each_episode_has_in_place_of_the_suites(tmp_path, capsys):
    assert main(["bench", "--list", "--object", "marker", "--hold", "multi-finger", "--out", str(tmp_path / "b")]) == 0
    lines = capsys.readouterr().out.splitlines()
    pinch = [ln for ln in lines if "parallel-jaw/banana/pinch/frontal" in ln]
    assert pinch and all(ln.endswith("(object marker, hold multi-finger)") for ln in pinch)
    r2h = [ln for ln in lines if "robot-to-human/" in ln]
    assert r2h and all(ln.endswith("(object marker)") for ln in r2h)  # no hold in a robot-to-human scene
