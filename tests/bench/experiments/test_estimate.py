"""`handoverkit experiment NAME --list`: the trials per pipeline and condition with an estimated
wall time, and the ETA while a run goes on; resuming runs only what is missing. No episode runs:
the trials' runner is replaced by one that makes outcomes."""
import handoverkit.bench.experiments as experiments
from handoverkit.bench.experiments import plan
from handoverkit.bench.experiments.estimate import (
    DEFAULT_EPISODE_WALL_S,
    EpisodeSpeed,
    Progress,
    duration,
    family_of,
    listing,
    measured_speeds,
)
from handoverkit.cli.main import main
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings, append_outcome, read_outcomes


def _outcome(trial, total_s=3.0):
    return EpisodeOutcome(episode_id=trial.key, scene="open-palm-golf-ball", policy=trial.policy, seed=trial.seed,
                          status=EpisodeStatus.SUCCESS, reason="held in the goal region",
                          timings=Timings(total_s=total_s, sim_time_s=9.0), max_human_force_n=2.0,
                          metrics={"object": trial.object, "trial": trial.key, "condition": trial.condition})


def test_families_and_their_default_speeds():
    assert family_of("soft-open-palm") == "soft" and family_of("dexterous-ahg") == "dexterous"
    assert family_of("fed-hanet-mv") == "parallel-jaw" and family_of("r2h-rule") == "robot-to-human"
    assert family_of("oracle-parallel-jaw") == "parallel-jaw"
    assert set(DEFAULT_EPISODE_WALL_S) == {"soft", "dexterous", "parallel-jaw", "robot-to-human"}
    assert [duration(s) for s in (45, 390, 3 * 3600)] == ["45 s", "6.5 min", "3.0 h"]


def test_the_listing_counts_per_pipeline_and_condition_with_a_total_and_an_estimate(tmp_path):
    trials = plan("dex-1", 2)  # 15 objects x frontal / lateral x 2 seeds
    done = {t.key for t in trials if t.condition == "frontal"}
    done = set(sorted(done)[:5])
    speeds = measured_speeds(["dexterous-ahg"], [tmp_path / "none.jsonl"])
    assert speeds["dexterous-ahg"].wall_s_per_episode == DEFAULT_EPISODE_WALL_S["dexterous"]
    assert "default for its family" in speeds["dexterous-ahg"].source
    lines = listing("dex-1", trials, done, speeds, jobs=2)
    assert lines[0] == "experiment dex-1: 60 episodes (55 to run) on 2 worker(s)"
    rows = {tuple(line.split()[:2]): line.split() for line in lines[3:5]}
    frontal, lateral = rows[("dexterous-ahg", "frontal")], rows[("dexterous-ahg", "lateral")]
    assert frontal[2:6] == ["15", "30", "5", "25"] and lateral[2:6] == ["15", "30", "0", "30"]
    assert frontal[7:] == ["50", "s"] and lateral[7:] == ["60", "s"]  # 4 s x 25 / 2 workers, 4 s x 30 / 2
    assert lines[6].split() == ["total", "15", "60", "5", "55", "1.8", "min"]
    assert lines[-1].startswith("  dexterous-ahg: 4.0 s, default for its family")


def test_the_speed_is_measured_from_a_previous_runs_results(tmp_path):
    trials = plan("soft-1", 1)
    results = tmp_path / "episodes.jsonl"
    for t, s in zip([t for t in trials if t.policy == "soft-open-palm"][:3], (2.0, 4.0, 6.0)):
        append_outcome(results, _outcome(t, s))
    speeds = measured_speeds(["soft-open-palm", "soft-baseline-pinch"], [tmp_path / "missing.jsonl", results])
    assert speeds["soft-open-palm"] == EpisodeSpeed(wall_s_per_episode=4.0,
                                                    source=f"measured: mean of 3 episode(s) in {results}")
    assert speeds["soft-baseline-pinch"].wall_s_per_episode == DEFAULT_EPISODE_WALL_S["soft"]


def test_the_eta_follows_the_measured_pace():
    trials = plan("dex-1", 1)[:4]
    now = [0.0]
    progress = Progress(trials, {"dexterous-ahg": EpisodeSpeed(wall_s_per_episode=10.0, source="test")}, jobs=1,
                        clock=lambda: now[0])
    assert progress.expected_s() == 40.0
    now[0] = 20.0  # the first episode took twice its estimate: the rest is expected to as well
    assert progress.done(trials[0].key) == "[1/4, 20 s elapsed, ETA 60 s]"
    now[0] = 30.0
    assert progress.done(trials[1].key) == "[2/4, 30 s elapsed, ETA 30 s]"
    progress.done(trials[2].key)
    assert progress.done(trials[3].key).endswith("ETA done]")


def test_list_runs_nothing_and_a_run_prints_its_eta_and_resumes(tmp_path, capsys, monkeypatch):
    out = tmp_path / "soft-1"
    assert main(["experiment", "soft-1", "--trials", "1", "--out", str(out), "--list"]) == 0
    text = capsys.readouterr().out
    assert "experiment soft-1: 30 episodes (30 to run) on 1 worker(s)" in text and "est. wall" in text
    assert "soft-open-palm: 12.5 s, default for its family" in text and not out.exists()
    ran = []

    def fake_trial(trial, max_sim_s=25.0):
        ran.append(trial.key)
        return _outcome(trial)

    monkeypatch.setattr(experiments, "run_trial", fake_trial)
    results = out / "episodes.jsonl"
    append_outcome(results, _outcome(plan("soft-1", 1)[0]))  # an interrupted earlier run left one episode
    assert main(["experiment", "soft-1", "--trials", "1", "--out", str(out), "--resume"]) == 0
    printed = "".join(capsys.readouterr())  # the progress lines are written above tqdm's bar
    assert "30 episodes, 1 already in" in printed and len(ran) == 29
    # the earlier episode measured soft-open-palm (3 s; 14 left), soft-baseline-pinch has its default (12.5 s; 15)
    assert "estimated wall time 3.8 min for 29 episode(s)" in printed
    assert "[1/29," in printed and "[29/29," in printed and "ETA done]" in printed
    assert len(read_outcomes(results)) == 30
    assert main(["experiment", "soft-1", "--trials", "1", "--out", str(out)]) == 0  # nothing left: nothing run
    assert len(ran) == 29 and "30 episodes, 30 already in" in capsys.readouterr().out
    assert main(["experiment", "soft-1", "--trials", "1", "--out", str(out), "--list"]) == 0
    text = capsys.readouterr().out
    assert "30 episodes (0 to run)" in text and "soft-open-palm: 3.0 s, measured: mean of 15 episode(s)" in text
