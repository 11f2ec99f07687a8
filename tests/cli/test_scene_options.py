"""One set of scene options (cli/scene_options.py) in `scene render`, `perceive`, `episode`, `demo`,
`bench` and `experiment`: each command takes them, a bad value is one line naming the accepted ones,
and a message names only flags the command has. No episode runs here unless the test is marked."""
import argparse
import re
import shlex
from pathlib import Path

import pytest

from handoverkit.cli.main import build_parser, main
from handoverkit.cli.scene_options import add_scene_options, check_effector, part_swaps, scene_from
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings

ROOT = Path(__file__).resolve().parents[2]
SIX = (["scene", "render"], ["perceive"], ["episode"], ["demo"], ["bench"], ["experiment"])
PARTS = ["--arm", "ur5e", "--object", "marker", "--hold", "multi-finger", "--presentation", "lateral"]


def _outcome(kw: dict) -> EpisodeOutcome:
    """What a demo that ran nothing returns."""
    return EpisodeOutcome(episode_id="x", scene=kw["scene_name"], policy=kw["policy"], seed=0,
                          status=EpisodeStatus.SUCCESS, reason="", timings=Timings(), max_human_force_n=0.0)


def _help(command: list[str], capsys) -> str:
    with pytest.raises(SystemExit):
        build_parser().parse_args([*command, "--help"])
    return capsys.readouterr().out


@pytest.mark.parametrize("command", SIX, ids=" ".join)
def test_every_command_lists_plugin_once_in_its_help(command, capsys):
    text = _help(command, capsys)
    assert len(re.findall(r"^\s+--plugin MODULE", text, flags=re.M)) == 1, text
    assert "shared options" in text


@pytest.mark.parametrize("argv", [
    ["scene", "render", "pinch-banana", *PARTS, "--camera", "side"],
    ["perceive", "--scene", "pinch-banana", *PARTS, "--camera", "side"],
    ["episode", "pinch-banana", "multi-finger-marker", *PARTS],
    ["demo", "--scene", "pinch-banana", *PARTS, "--camera", "side"],
], ids=lambda a: " ".join(a[:2]))
def test_the_scene_commands_compose_the_same_scene_from_the_same_flags(argv):
    args = build_parser().parse_args([*argv, "--effector", "dexterous-hand", "--plugin", "unused"])
    assert part_swaps(args) == {"arm": "ur5e", "effector": "dexterous-hand", "object": "marker", "hold": "multi-finger",
                                "presentation": "lateral"}
    config = scene_from(args, "pinch-banana")
    assert (config.arm, config.effector, config.object) == ("ur5e", "dexterous-hand", "marker")
    assert (config.giver.hold.value, config.giver.presentation.value) == ("multi-finger", "lateral")


def test_demo_takes_the_effector_and_object_it_did_not_before(tmp_path, monkeypatch, capsys):
    seen = {}

    monkeypatch.setattr("handoverkit.bench.demo.run_demo", lambda out, **kw: seen.update(kw) or _outcome(kw))
    assert main(["demo", "--scene", "pinch-banana", "--policy", "dexterous-ahg", "--effector", "dexterous-hand",
                 "--object", "tennis-ball", "--camera", "side", "--out", str(tmp_path)]) == 0
    assert (seen["scene"].effector, seen["scene"].object, seen["camera"]) == ("dexterous-hand", "tennis-ball", "side")
    assert seen["scene_name"] == "pinch-banana"


def test_episode_runs_the_swapped_scene(tmp_path, capsys, fake_batch):
    assert main(["episode", "pinch-banana", *PARTS, "--episodes", "1", "--out", str(tmp_path)]) == 0
    [job] = fake_batch
    assert (job.spec.scene.arm, job.spec.scene.object, job.spec.scene.giver.presentation.value) == (
        "ur5e", "marker", "lateral")


def test_bench_swaps_parts_where_they_make_sense_and_says_where_not(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "--list", "--seeds", "1", "--arm", "ur5e", "--effector", "soft-hand-19", "--hold", "pinch"]) == 0
    out = capsys.readouterr().out
    assert "runs/bench/smoke-arm-ur5e-effector-soft-hand-19-hold-pinch/episodes.jsonl" in out
    assert "note: --effector soft-hand-19: in the 1 scene(s) with a soft end-effector" in out
    assert "note: --hold: the 1 robot-to-human scene(s) have no giver" in out
    from handoverkit.bench.benchmark import plan_bench

    plan = plan_bench("smoke", seeds=1, parts={"arm": "ur5e", "effector": "soft-hand-19", "hold": "pinch"})
    scenes = {j.spec.scene_name: j.spec.scene for j in plan.jobs}
    assert {c.arm for c in scenes.values()} == {"ur5e"}
    assert {c.effector for c in scenes.values()} == {"soft-hand-19", "parallel-jaw", "dexterous-hand"}
    assert {c.giver.hold.value for c in scenes.values() if c.giver is not None} == {"pinch"}
    assert len(plan.jobs) == len(plan_bench("smoke", seeds=1).jobs)  # every pipeline keeps its scenes


def test_bench_stamps_the_swapped_parts_and_refuses_to_resume_under_others(tmp_path, monkeypatch, capsys, fake_batch):
    monkeypatch.chdir(tmp_path)
    args = ["bench", "--pipelines", "r2h-rule", "--seeds", "1", "--out", "out"]
    assert main([*args, "--object", "mug"]) == 0
    assert '"bench_parts": ["object=mug"]' in (tmp_path / "out" / "episodes.jsonl").read_text()
    capsys.readouterr()
    assert main([*args, "--resume"]) == 2
    err = capsys.readouterr().err.strip()
    assert "run with object=mug, not with the suite's own parts" in err and len(err.splitlines()) == 1
    assert main(["bench", "--faults", "--list", "--arm", "ur5e"]) == 2
    assert "--faults" in capsys.readouterr().err


def test_experiment_keeps_its_soft_effector_through_the_shared_options(tmp_path, capsys):
    assert main(["experiment", "soft-2", "--effector", "soft-hand-19", "--dry-run", "--out", str(tmp_path)]) == 0
    assert "dry run" in capsys.readouterr().out
    with pytest.raises(SystemExit):  # argparse: not an option of the experiments
        main(["experiment", "soft-2", "--object", "marker", "--dry-run"])
    assert "unrecognized arguments: --object" in capsys.readouterr().err


@pytest.mark.parametrize("argv, expected", [
    (["scene", "render", "pinch-banana", "--arm", "ur10"], "unknown arm 'ur10'; accepted: iiwa7, panda, ur5e"),
    (["perceive", "--scene", "pinch-banana", "--presentation", "sideways"],
     "unknown presentation 'sideways'; accepted: frontal, lateral"),
    (["episode", "pinch-banana", "--effector", "claw"], "unknown end-effector 'claw'; accepted: dexterous-hand, "),
    (["demo", "--hold", "fist"], "unknown hold 'fist'; accepted: multi-finger, open-palm, pinch"),
    (["demo", "--camera", "nope"], "unknown camera 'nope'; accepted: front, overview, palm-kinect, side, wrist"),
    (["scene", "render", "pinch-banana", "--camera", "nope"], "unknown camera 'nope'; accepted: all, front, overview, "
                                                               "side, wrist"),
    (["bench", "--list", "--object", "anvil"], "unknown object 'anvil'; accepted: "),
    (["bench", "--list", "--suite", "smoke", "--pipelines", "soft-open-palm", "--effector", "claw"],
     "unknown end-effector 'claw'; accepted: "),
    (["experiment", "soft-2", "--effector", "claw", "--dry-run"], "unknown end-effector 'claw'; accepted: "),
    (["demo", "--scene", "robot-to-human-hammer", "--policy", "r2h-rule", "--hold", "pinch"],
     "scene 'robot-to-human-hammer' has no giver"),
])
def test_a_bad_value_is_one_line_naming_the_accepted_ones(argv, expected, monkeypatch, capsys):
    monkeypatch.setattr("handoverkit.bench.batch.run_batch", lambda *a, **k: pytest.fail("an episode ran"))
    monkeypatch.setattr("handoverkit.bench.demo.run_demo", lambda *a, **k: pytest.fail("a demo ran"))
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and expected in err, err
    assert len(err.splitlines()) == 1


@pytest.mark.parametrize("argv", [
    ["demo", "--scene", "pinch-banana", "--policy", "dexterous-ahg"],
    ["episode", "pinch-banana", "--policy", "soft-open-palm"],
])
def test_the_effector_mismatch_names_the_fitting_effectors_and_the_flag_the_command_has(argv, monkeypatch, capsys):
    monkeypatch.setattr("handoverkit.bench.demo.run_demo", lambda *a, **k: pytest.fail("a demo ran"))
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "scene 'pinch-banana' has 'parallel-jaw'; end-effectors that fit: " in err
    assert err.endswith("(swap it with --effector NAME)") and len(err.splitlines()) == 1


def test_a_command_without_effector_is_never_told_to_use_it():
    p = argparse.ArgumentParser()
    add_scene_options(p, scene="option", parts=("object",), giver=False)
    args = p.parse_args(["--scene", "pinch-banana"])
    with pytest.raises(ConfigError) as exc:
        check_effector(args, "soft-open-palm", scene_from(args), "pinch-banana")
    assert "--" not in str(exc.value) and "end-effectors that fit: soft-hand, soft-hand-19" in str(exc.value)
    from handoverkit.bench.demo import run_demo

    with pytest.raises(ConfigError) as exc:  # the Python API names no flag either
        run_demo(Path("/nonexistent/never-written"), scene_name="pinch-banana", policy="soft-open-palm")
    assert "--" not in str(exc.value) and "needs a soft end-effector" in str(exc.value)


def test_a_plugin_object_after_the_command(tmp_path, monkeypatch, capsys, isolated_registries):
    plugin = tmp_path / "my_objects.py"
    plugin.write_text("from dataclasses import replace\n"
                      "from handoverkit.sim.objects import OBJECTS\n"
                      "OBJECTS.add('my-marker', replace(OBJECTS.get('marker'), name='my-marker'))\n")
    seen = {}
    monkeypatch.setattr("handoverkit.bench.demo.run_demo", lambda out, **kw: seen.update(kw) or _outcome(kw))
    assert main(["demo", "--scene", "pinch-banana", "--policy", "oracle-parallel-jaw", "--object", "my-marker",
                 "--plugin", str(plugin), "--out", str(tmp_path / "d")]) == 0
    assert seen["scene"].object == "my-marker"


def _doc_commands() -> list[str]:
    """The README's and docs' `handoverkit` command lines of the six commands (one line each)."""
    found = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for block in re.findall(r"```(?:bash|sh|console)?\n(.*?)```", page.read_text(), flags=re.S):
            for line in block.splitlines():
                m = re.search(r"(?:^|\s|/)handoverkit ((?:--plugin \S+ )*(?:scene render|perceive|episode|demo|bench|"
                              r"experiment)\b.*)", line)
                if m and not line.rstrip().endswith("\\"):
                    found.append(re.split(r"\s+#|\s&&|\s\||\s>", m.group(1))[0].strip())
    return found


def test_the_docs_commands_of_the_six_commands_parse():
    commands = _doc_commands()
    assert len(commands) > 40
    parser, bad = build_parser(), []
    for command in commands:
        argv = shlex.split(command)
        if "[" in command or (argv[0] == "experiment" and argv[1:2] in (["fed-train"], ["fed-compare"], ["dex-sim"])):
            continue  # a usage line ([OPTIONAL]), or an offline experiment (it parses its own options)
        try:
            parser.parse_args(argv)
        except SystemExit as exc:
            if exc.code != 0:
                bad.append(f"handoverkit {command}")
    assert not bad, f"documented commands that do not parse: {bad}"


@pytest.mark.sim
@pytest.mark.episode
def test_a_real_demo_with_a_swapped_object(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--scene", "pinch-banana", "--policy", "oracle-parallel-jaw", "--object", "marker",
                 "--out", str(out)]) == 0
    text = (out / "report.md").read_text()
    assert "Scene `pinch-banana`: panda arm, parallel-jaw, object marker" in text
    assert (out / "episode.mp4").stat().st_size > 100
