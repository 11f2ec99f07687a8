"""Reports from results files: bad lines named, several files and folders, composite grouping,
the commonest failure reason, and swapped parts in the set-up's name."""
import pytest

from handoverkit.bench.report import format_table, summarize
from handoverkit.cli.main import main
from handoverkit.core.errors import ResultsError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings, append_outcome, read_outcomes


def _outcome(seed, status=EpisodeStatus.SUCCESS, obj="banana", policy="p", setup="pinch-banana", reason="ok"):
    return EpisodeOutcome(episode_id=f"{setup}/{policy}/{seed}", scene="pinch-banana", policy=policy, seed=seed,
                          status=status, reason=reason, timings=Timings(total_s=1.0), max_human_force_n=0.0,
                          metrics={"object": obj, "hold": "pinch"})


def test_a_line_that_is_no_episode_is_named_with_its_file_and_line(tmp_path):
    path = tmp_path / "r.jsonl"
    append_outcome(path, _outcome(0))
    with path.open("a") as f:
        f.write("{bad\n")
    append_outcome(path, _outcome(1))
    with pytest.raises(ResultsError, match=r"r.jsonl:2: not an episode result"):
        read_outcomes(path)
    warnings = []
    assert len(read_outcomes(path, skip_bad=True, warn=warnings.append)) == 2 and "r.jsonl:2" in warnings[0]


def test_a_torn_last_line_from_a_crash_is_skipped_silently(tmp_path):
    path = tmp_path / "r.jsonl"
    append_outcome(path, _outcome(0))
    with path.open("a") as f:
        f.write('{"episode_id": "x", "sce')  # no newline: the write was cut off
    assert len(read_outcomes(path)) == 1


def test_the_report_command_refuses_a_bad_file_in_one_line_and_skips_with_a_flag(tmp_path, capsys):
    bad = tmp_path / "bad.jsonl"
    bad.write_text("{bad\n")
    assert main(["report", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.jsonl:1" in err and "--skip-bad" in err and err.count("\n") == 1
    assert main(["report", str(bad), "--skip-bad"]) == 2  # nothing left to report is an error too
    assert "no episode results" in capsys.readouterr().err
    append_outcome(bad, _outcome(0, obj="lime", setup="pinch-banana+lime"))
    assert main(["report", str(bad), "--skip-bad"]) == 0
    assert "skipped" in capsys.readouterr().err


def test_several_files_and_folders_group_by_object_and_policy_with_reasons(tmp_path, capsys):
    a, b = tmp_path / "a.jsonl", tmp_path / "sub" / "b.jsonl"
    append_outcome(a, _outcome(0, obj="lime", setup="pinch-banana+lime"))
    append_outcome(b, _outcome(1, EpisodeStatus.GRASP_FAILURE, obj="box", setup="pinch-banana+box",
                               reason="the jaws closed but do not hold the object"))
    assert main(["report", str(a), str(tmp_path / "sub"), "--by", "object,policy"]) == 0
    out = capsys.readouterr().out
    assert "lime / p" in out and "box / p" in out and "1x the jaws closed" in out
    assert main(["report", str(tmp_path)]) == 0  # a folder: every results file under it
    out = capsys.readouterr().out
    assert "pinch-banana+lime" in out and "pinch-banana+box" in out
    assert main(["report", str(a), "--by", "colour"]) == 2
    assert "--by takes" in capsys.readouterr().err


def test_the_summary_names_the_swapped_object():
    rows = summarize([_outcome(0, setup="pinch-banana+lime"), _outcome(1, setup="pinch-banana+box")])
    text = format_table(rows)
    assert "pinch-banana+lime" in text and "pinch-banana+box" in text


def test_episode_ids_name_every_swapped_part():
    from dataclasses import replace

    from handoverkit.bench.episode import EpisodeSpec, _scene_label
    from handoverkit.sim.config import HoldType
    from handoverkit.sim.scenes import SCENES, compose

    reg = SCENES.get("pinch-banana")
    cfg = replace(compose("pinch-banana", object="lime", arm="ur5e"), giver=replace(reg.giver, hold=HoldType.MULTI_FINGER))
    assert _scene_label(EpisodeSpec(scene_name="pinch-banana", scene=cfg, seed=0)) == "pinch-banana+lime+ur5e+multi-finger"
    assert _scene_label(EpisodeSpec(scene_name="pinch-banana", scene=reg, seed=0)) == "pinch-banana"
