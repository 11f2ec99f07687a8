"""`handoverkit bench`: the suite is fixed and covers every pipeline, episodes are resumable and
repeatable, and the leaderboard is made from the results file alone."""
import csv
import json

import pytest

from handoverkit.bench.benchmark import eligible, finished, plan_bench, stamp
from handoverkit.bench.leaderboard import rows, time_to_handover_s, write_leaderboard
from handoverkit.bench.suite import FAMILIES, suite_scenes
from handoverkit.cli.main import main
from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings, append_outcome
from handoverkit.pipelines import PIPELINES


def test_the_suite_is_fixed_and_every_pipeline_has_scenes():
    scenes = suite_scenes("v1")
    assert len(scenes) == 155 and len({s.key for s in scenes}) == len(scenes)
    assert {s.family for s in scenes} == set(FAMILIES)
    assert [s.key for s in suite_scenes("v1")] == [s.key for s in scenes]  # the same every time
    plan = plan_bench("v1", seeds=1)
    assert not plan.skipped and {j.policy for j in plan.jobs} == set(PIPELINES.names())
    for job in plan.jobs:  # a pipeline only on scenes with its end-effector and direction
        scene = next(s for s in scenes if s.key == job.spec.scene_name)
        assert eligible(job.policy, scene)
        assert (scene.config.giver is None) == bool(PIPELINES.get(job.policy).strategy.robot_to_human)
    with pytest.raises(UnknownNameError):
        plan_bench("v1", ["no-such-pipeline"])
    with pytest.raises(ConfigError):
        plan_bench("v1", seeds=0)


def _outcome(policy, status, scene="parallel-jaw/banana/pinch/frontal", seed=0, release=None, force=2.0):
    return EpisodeOutcome(episode_id=f"{scene}/{policy}/{seed}", scene=scene, policy=policy, seed=seed, status=status,
                          reason="", timings=Timings(sim_time_s=10.0, perception_s=0.5, planning_s=0.1),
                          max_human_force_n=force, release_time_s=release)


def test_the_leaderboard_from_results(tmp_path):
    outs = [stamp(_outcome("a", EpisodeStatus.SUCCESS, release=4.0), "smoke"),
            stamp(_outcome("a", EpisodeStatus.HUMAN_CONTACT, seed=1, force=150.0), "smoke"),
            stamp(_outcome("b", EpisodeStatus.SUCCESS, release=3.0), "smoke")]
    table = rows(outs)
    assert [r["pipeline"] for r in table] == ["b", "a"]  # best first
    a = table[1]
    assert a["success"] == 0.5 and a["human_contact"] == 0.5 and a["max_human_force_n"] == 150.0
    assert a["time_to_handover_s"] == 4.0 and time_to_handover_s(outs[1]) is None
    report = write_leaderboard(outs, tmp_path, "t").read_text()
    assert "| a | parallel-jaw | 2 | 50 % (1/2) | 9-91 % | 50 % (1) |" in report and "75.23 %" in report
    with (tmp_path / "leaderboard.csv").open() as f:
        assert [r["pipeline"] for r in csv.DictReader(f)] == ["b", "a"]
    # A results file of another suite or version is refused, not mixed in.
    results = tmp_path / "episodes.jsonl"
    for o in outs:
        append_outcome(results, o)
    assert len(finished(results, "smoke")[1]) == 3
    with pytest.raises(ConfigError, match="another --out"):
        finished(results, "v1")


@pytest.mark.episode
@pytest.mark.sim
def test_bench_runs_resumes_and_repeats(tmp_path, capsys):
    args = ["bench", "--pipelines", "fed-hanet-mv", "--seeds", "1", "--max-sim-s", "4"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    first = [json.loads(line) for line in (tmp_path / "a" / "episodes.jsonl").read_text().splitlines()]
    assert len(first) == 2 and {o["metrics"]["bench_suite"] for o in first} == {"smoke"}
    assert (tmp_path / "a" / "leaderboard.csv").exists() and (tmp_path / "a" / "leaderboard.png").exists()
    assert main([*args, "--out", str(tmp_path / "a")]) == 2  # refuses to overwrite without --resume
    assert "--resume" in capsys.readouterr().err
    assert main([*args, "--out", str(tmp_path / "a"), "--resume"]) == 0  # nothing left to run
    assert len((tmp_path / "a" / "episodes.jsonl").read_text().splitlines()) == 2
    assert main([*args, "--out", str(tmp_path / "b")]) == 0  # the same seeds, the same results
    second = [json.loads(line) for line in (tmp_path / "b" / "episodes.jsonl").read_text().splitlines()]
    key = lambda o: (o["scene"], o["seed"])  # noqa: E731
    assert [(o["status"], round(o["timings"]["sim_time_s"], 3)) for o in sorted(first, key=key)] == \
        [(o["status"], round(o["timings"]["sim_time_s"], 3)) for o in sorted(second, key=key)]


def test_bench_settings_are_routed_to_the_pipelines_that_take_them_and_reach_their_config(tmp_path, monkeypatch):
    """`--set FIELD=VALUE` reaches every benchmarked pipeline with FIELD, `PIPELINE:FIELD=VALUE`
    that one; each job builds its policy with them (no episode runs)."""
    import shutil

    from handoverkit.bench import episode
    from handoverkit.grasping.orientation import DEFAULT_ORIENTATIONS_PATH

    path = tmp_path / "mine.json"
    shutil.copy(DEFAULT_ORIENTATIONS_PATH, path)
    plan = plan_bench("smoke", ["r2h-observation", "r2h-rule", "soft-open-palm"], seeds=1,
                      settings=(f"orientations={path}", "r2h-rule:spine.lift_m=0.12"))
    overrides = {j.policy: j.overrides for j in plan.jobs}
    assert overrides == {"r2h-observation": (f"orientations={path}",), "r2h-rule": ("spine.lift_m=0.12",),
                         "soft-open-palm": ()}
    built = []
    monkeypatch.setattr(episode, "run_episode", lambda spec, make, **kw: built.append((make(), kw["overrides"])))
    episode.run_job(next(j for j in plan.jobs if j.policy == "r2h-observation"))
    assert built[0][0].strategy.config.orientations == str(path) and built[0][1] == (f"orientations={path}",)
    height = plan_bench("smoke", ["r2h-observation", "r2h-rule", "soft-open-palm"], seeds=1,
                        settings=("handover_height_m=1.1",))
    assert {j.policy for j in height.jobs if j.overrides} == {"r2h-observation", "r2h-rule"}  # soft has no such field
    with pytest.raises(ConfigError, match=r"no pipeline of bench smoke has a field 'bogus'; accepted: .*orientations"):
        plan_bench("smoke", ["r2h-observation"], settings=("bogus=1",))
    with pytest.raises(ConfigError, match="r2h-observation is not among the pipelines of bench smoke"):
        plan_bench("smoke", ["r2h-rule"], settings=(f"r2h-observation:orientations={path}",))
    with pytest.raises(UnknownNameError):
        plan_bench("smoke", ["r2h-rule"], settings=("no-such-pipeline:spine.lift_m=0.1",))
    with pytest.raises(ConfigError, match="oracle-r2h has no configuration"):
        plan_bench("smoke", ["oracle-r2h"], settings=("oracle-r2h:spine.lift_m=0.1",))
    (tmp_path / "bad.json").write_text("[")
    with pytest.raises(ConfigError, match="bad.json: not JSON"):
        plan_bench("smoke", ["r2h-observation"], settings=(f"orientations={tmp_path / 'bad.json'}",))


def test_a_bench_results_file_of_other_settings_is_refused(tmp_path):
    results = tmp_path / "episodes.jsonl"
    append_outcome(results, stamp(_outcome("r2h-observation", EpisodeStatus.SUCCESS), "smoke", ("orientations=a.json",)))
    assert len(finished(results, "smoke", settings=("orientations=a.json",))[1]) == 1
    with pytest.raises(ConfigError, match="run with --set orientations=a.json, not with no --set: use another --out"):
        finished(results, "smoke")
    with pytest.raises(ConfigError, match="another --out"):
        finished(results, "smoke", settings=("orientations=b.json",))


def test_a_pipeline_with_no_handover_shows_a_dash_not_nan(tmp_path):
    outs = [stamp(_outcome("c", EpisodeStatus.OBJECT_DROP), "smoke")]
    report = write_leaderboard(outs, tmp_path, "t").read_text()
    lines = report.splitlines()
    head = [c.strip() for c in next(line for line in lines if line.startswith("| pipeline |")).split("|")]
    row = [c.strip() for c in next(line for line in lines if line.startswith("| c |")).split("|")]
    assert "nan" not in row and row[head.index("to handover (s)")] == "-"
    assert row[head.index("total (s, sim)")] == "10.00"
