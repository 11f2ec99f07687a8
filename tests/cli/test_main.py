"""The command line: help everywhere, one-line errors that list what is accepted, real outputs."""
import subprocess
import sys

import pytest

from handoverkit.cli.main import build_parser, main


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "handoverkit.cli.main", *args], capture_output=True, text=True,
                          timeout=300)


@pytest.mark.parametrize("args", [["--help"], ["scene", "--help"], ["scene", "list", "--help"],
                                  ["scene", "render", "--help"], ["episode", "--help"], ["demo", "--help"],
                                  ["report", "--help"]])
def test_every_subcommand_has_help(args, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(args)
    assert exc.value.code == 0
    assert "usage: handoverkit" in capsys.readouterr().out


@pytest.mark.parametrize("args, expected", [
    (["scene", "render", "no-such-scene"], "unknown scene 'no-such-scene'; accepted: "),
    (["scene", "render", "pinch-banana", "--object", "anvil"], "unknown object 'anvil'; accepted: "),
    (["scene", "render", "pinch-banana", "--camera", "nope"], "unknown camera 'nope'; accepted: "),
    (["scene", "render", "pinch-banana", "--hold", "fist"], "unknown hold 'fist'; accepted: multi-finger, open-palm, pinch"),
    (["scene", "render", "robot-to-human-hammer", "--hold", "pinch"], "has no giver"),
    (["episode", "pinch-banana", "--policy", "magic"], "unknown policy 'magic'; accepted: "),
    (["episode", "pinch-banana", "--episodes", "0"], "--episodes must be at least 1"),
    (["report", "/no/such/file.jsonl"], "no results file"),
    (["episode", "open-palm-golf-ball", "--episodes", "1", "--out", "/tmp/hk-mismatch"], "needs a parallel-jaw end-effector"),
    (["episode", "pinch-banana", "--policy", "soft-open-palm", "--out", "/tmp/hk-mismatch"], "needs a soft end-effector"),
])
@pytest.mark.sim
def test_bad_input_gets_one_line_naming_the_problem(args, expected, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and expected in err
    assert len(err.splitlines()) == 1 and "Traceback" not in err


def test_an_impossible_pose_is_a_one_line_error_from_the_console():
    # A 24 cm box cannot be pinched between two fingertips: the object would pass through the hand.
    r = _run("scene", "render", "pinch-banana", "--object", "side-box-long", "--camera", "front", "--out", "/tmp/x")
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "intersects" in r.stderr


def test_scene_list_names_the_parts(capsys):
    assert main(["scene", "list"]) == 0
    out = capsys.readouterr().out
    for word in ("pinch-banana", "panda", "parallel-jaw", "open-palm", "realsense-d435", "banana"):
        assert word in out


@pytest.mark.sim
def test_scene_render_writes_colour_depth_and_segmentation(tmp_path, capsys):
    assert main(["scene", "render", "pinch-banana", "--camera", "front", "--out", str(tmp_path), "--randomize", "1"]) == 0
    for kind in ("color", "depth", "segmentation"):
        assert (tmp_path / f"pinch-banana-randomize1_front_{kind}.png").stat().st_size > 1000
    # another object in the same scene gets its own files
    assert main(["scene", "render", "pinch-banana", "--camera", "front", "--out", str(tmp_path), "--object", "marker"]) == 0
    assert (tmp_path / "pinch-banana-marker_front_color.png").is_file()
    assert len(list(tmp_path.glob("*_front_color.png"))) == 2


@pytest.mark.sim
def test_perceive_writes_an_overlay_and_a_json_of_what_it_found(tmp_path, capsys):
    import json

    assert main(["perceive", "--scene", "open-palm-golf-ball", "--camera", "overview", "--out", str(tmp_path)]) == 0
    found = json.loads((tmp_path / "open-palm-golf-ball_overview_perception.json").read_text())
    assert found["ok"], found["failure"]
    assert 0.02 < min(found["box"]["extent_m"]) and max(found["box"]["extent_m"]) < 0.08  # a 4.3 cm golf ball
    assert (tmp_path / "open-palm-golf-ball_overview_overlay.png").stat().st_size > 1000
    assert main(["perceive", "--scene", "open-palm-golf-ball", "--camera", "overview", "--complete-box",
                 "--out", str(tmp_path / "completed")]) == 0
    done = json.loads((tmp_path / "completed" / "open-palm-golf-ball_overview_perception.json").read_text())
    assert done["box_hidden_side_completed"] and not found["box_hidden_side_completed"]
    assert done["box"]["extent_m"][2] >= found["box"]["extent_m"][2]  # deeper along the hand normal, never thinner


@pytest.mark.parametrize("args, expected", [
    (["perceive"], "exactly one of --scene NAME or --recorded FOLDER"),
    (["perceive", "--recorded", "/no/such/folder"], "recorded folder /no/such/folder does not exist"),
    (["perceive", "--scene", "pinch-banana", "--segmenter", "magic"], "unknown segmenter 'magic'"),
])
def test_perceive_bad_input_is_one_line(args, expected, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and len(err.splitlines()) == 1


def test_experiment_settings_name_the_default_folder_and_a_bad_one_is_one_line(tmp_path, monkeypatch, capsys):
    """Results under a setting resume from, and report into, their own folder (every episode is on
    record there, so nothing runs)."""
    from handoverkit.bench.experiments import plan
    from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings, append_outcome

    monkeypatch.chdir(tmp_path)
    out = tmp_path / "runs" / "experiments" / "soft-givers-preshape-0.5"
    for trial in plan("soft-givers", 1, overrides=("preshape=0.5",)):
        append_outcome(out / "episodes.jsonl", EpisodeOutcome(
            episode_id=trial.key, scene="open-palm-golf-ball", policy=trial.policy, seed=0,
            status=EpisodeStatus.GRASP_FAILURE, reason="", timings=Timings(), max_human_force_n=0.0,
            metrics={"object": trial.object, "trial": trial.key, "cell": None, "condition": trial.condition,
                     "settings": list(trial.overrides)}))
    assert main(["experiment", "soft-givers", "--trials", "1", "--set", "preshape=0.5"]) == 0
    assert (out / "report.md").is_file() and not (tmp_path / "runs" / "experiments" / "soft-givers").exists()
    capsys.readouterr()
    assert main(["experiment", "soft-1", "--set", "no_such_field=1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "no_such_field" in err and len(err.splitlines()) == 1


@pytest.mark.episode
@pytest.mark.sim
def test_experiment_resumes_and_runs_the_rest_in_worker_processes(tmp_path):
    """All but the last two episodes of soft-1 (one trial each) are on record; --jobs 2 runs
    those two in spawned processes and writes the report."""
    import json

    from handoverkit.bench.experiments import plan
    from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings, append_outcome

    trials = plan("soft-1", 1)
    results = tmp_path / "episodes.jsonl"
    for trial in trials[:-2]:
        append_outcome(results, EpisodeOutcome(
            episode_id=trial.key, scene="open-palm-golf-ball", policy=trial.policy, seed=0,
            status=EpisodeStatus.GRASP_FAILURE, reason="", timings=Timings(), max_human_force_n=0.0,
            metrics={"object": trial.object, "trial": trial.key, "cell": None, "condition": ""}))
    assert main(["experiment", "soft-1", "--trials", "1", "--jobs", "2", "--max-sim-s", "3", "--out", str(tmp_path)]) == 0
    rows = [json.loads(line) for line in results.read_text().splitlines()]
    assert sorted(r["metrics"]["trial"] for r in rows) == sorted(t.key for t in trials)
    assert (tmp_path / "report.md").is_file()


def test_experiment_r2h_takes_a_user_orientation_file(tmp_path, monkeypatch, capsys):
    """`experiment r2h --set orientations=FILE`: the observation method's trials carry it, the default
    folder is named after it, a bad file is one line naming it (the batch runner is replaced: no episode)."""
    import shutil

    from handoverkit.grasping.orientation import DEFAULT_ORIENTATIONS_PATH

    monkeypatch.chdir(tmp_path)
    shutil.copy(DEFAULT_ORIENTATIONS_PATH, tmp_path / "mine.json")
    ran = []
    monkeypatch.setattr("handoverkit.bench.batch.run_batch", lambda fn, todo, **kw: ran.extend(todo) or iter(()))
    assert main(["experiment", "r2h", "--trials", "1", "--set", "orientations=mine.json"]) == 0
    assert {t.policy: t.overrides for t in ran}["r2h-observation"] == ("orientations=mine.json",)
    assert {t.overrides for t in ran if t.policy != "r2h-observation"} == {()}
    assert (tmp_path / "runs" / "experiments" / "r2h-orientations-mine.json" / "report.md").is_file()
    capsys.readouterr()
    (tmp_path / "broken.json").write_text("{")
    ran.clear()
    for setting, expected in (("orientations=broken.json", "broken.json: not JSON"),
                              ("bogus=1", "has a field 'bogus'; accepted: ")):
        assert main(["experiment", "r2h", "--set", setting]) == 2
        err = capsys.readouterr().err.strip()
        assert expected in err and len(err.splitlines()) == 1 and not ran


def test_experiment_dry_run_lists_the_episodes_per_pipeline_and_runs_none(tmp_path, capsys):
    out = tmp_path / "soft2"
    assert main(["experiment", "soft-2", "--dry-run", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "soft-2: 156 episodes, 0 already in" in text
    assert "soft-open-palm: 78 to run over 3 object(s)" in text and "soft-baseline-pinch: 78 to run" in text
    assert not out.exists()  # nothing run, nothing written


def test_a_bug_is_one_line_naming_it_and_the_traceback_comes_on_request(monkeypatch, capsys):
    import handoverkit.cli.main as cli

    def broken(args):
        raise AttributeError("'Thing' object has no attribute '_look'")

    monkeypatch.setattr(cli, "cmd_pipeline_list", broken)  # bound when main builds its parser
    monkeypatch.delenv("HANDOVERKIT_TRACEBACK", raising=False)
    assert main(["pipeline", "list"]) == 3
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("internal error, a bug in handoverkit: AttributeError:")
    assert "_look" in err and "HANDOVERKIT_TRACEBACK=1" in err
    monkeypatch.setenv("HANDOVERKIT_TRACEBACK", "1")
    with pytest.raises(AttributeError):
        main(["pipeline", "list"])
