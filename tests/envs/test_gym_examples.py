"""The two Gymnasium examples in scripts/ run, briefly (docs/gym.md has their full runs)."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.sim  # in the two spawned workers, which conftest cannot count
def test_the_vector_example_steps_two_workers_through_an_episode_end():
    out = _script("gym_vector_example").run("handoverkit/ParallelJawHandover-v0", steps=5, workers=2, width_px=64,
                                            episode_s=0.2, seed=0)
    assert out["shapes"]["wrist_rgb"] == (2, 48, 64, 3) and out["shapes"]["joint_positions_rad"] == (2, 7)
    assert out["ended"] == {"timeout": 2} and len(out["returns"]) == 2  # each worker's 4-step episode, once


@pytest.mark.sim
def test_the_training_example_trains_a_round_and_compares_with_random(tmp_path, capsys):
    script = _script("gym_train_example")
    out = tmp_path / "policy.json"
    assert script.main(["--rounds", "1", "--episodes", "1", "--population", "2", "--elites", "1",
                        "--per-candidate", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "random: mean return" in printed and "trained: mean return" in printed and "1 rounds of 2 candidates" in printed
    saved = json.loads(out.read_text())
    assert len(saved["params"]) == 9 and saved["history"][0]["round"] == 1


def test_the_training_example_refuses_bad_numbers_in_one_line(capsys):
    with pytest.raises(SystemExit) as exc:
        _script("gym_train_example").main(["--elites", "5", "--population", "4"])
    assert exc.value.code == 2 and "1 <= --elites < --population" in capsys.readouterr().err
