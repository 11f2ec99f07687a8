"""`handoverkit experiment r2h --set`: each setting reaches the methods whose config takes it, is
checked before any episode, and is recorded with every outcome (no episode runs here)."""
import json
import shutil

import pytest

from handoverkit.bench.experiments import base, done_keys, plan, r2h, run_trial
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings, append_outcome
from handoverkit.grasping.orientation import DEFAULT_ORIENTATIONS_PATH


@pytest.fixture
def orientations(tmp_path):
    path = tmp_path / "my_orientations.json"
    shutil.copy(DEFAULT_ORIENTATIONS_PATH, path)
    return path


def _outcome(trial, settings):
    return EpisodeOutcome(episode_id=trial.key, scene=r2h.SCENE, policy=trial.policy, seed=trial.seed,
                          status=EpisodeStatus.SUCCESS, reason="", timings=Timings(), max_human_force_n=0.0,
                          metrics={"object": trial.object, "trial": trial.key, "settings": list(settings)})


def test_orientations_reach_r2h_observation_only_and_its_policy_config(orientations, monkeypatch):
    setting = f"orientations={orientations}"
    trials = plan("r2h", 1, overrides=(setting,))
    assert {t.policy for t in trials if t.overrides} == {"r2h-observation"}
    assert {t.overrides for t in trials if t.policy == "r2h-observation"} == {(setting,)}
    built = []

    def fake_episode(spec, make_policy):  # the trial's own policy factory, without an episode
        built.append(make_policy())
        return _outcome(trial, ())

    monkeypatch.setattr(base, "run_episode", fake_episode)
    trial = next(t for t in trials if t.policy == "r2h-observation")
    outcome = run_trial(trial)
    assert built[0].strategy.config.orientations == str(orientations)
    assert outcome.metrics["settings"] == [setting]
    trial = next(t for t in trials if t.policy == "r2h-rule")
    assert run_trial(trial).metrics["settings"] == [] and not hasattr(built[1].strategy.config, "orientations")


def test_a_shared_field_reaches_every_method_that_has_it_and_one_pipeline_can_be_named(orientations):
    by_policy = {t.policy: t.overrides for t in plan("r2h", 1, overrides=("spine.lift_m=0.12",))}
    assert by_policy == {"r2h-rule": ("spine.lift_m=0.12",), "r2h-observation": ("spine.lift_m=0.12",),
                         "r2h-random": ("spine.lift_m=0.12",), "oracle-r2h": ()}  # the oracle has no settings
    by_policy = {t.policy: t.overrides for t in plan("r2h-all", 1, overrides=("r2h-random:random_draws=3",))}
    assert by_policy["r2h-random"] == ("random_draws=3",) and by_policy["r2h-rule"] == ()


@pytest.mark.parametrize("setting, expected", [
    ("bogus=1", r"no pipeline of experiment r2h has a field 'bogus'; accepted: .*orientations"),
    ("r2h-rule:orientations=x.json", r"r2h-rule: unknown field 'orientations'.*accepted: .*spine"),
    ("fed-hanet-mv:depth_clip_m=0.7", "fed-hanet-mv is not among the pipelines of experiment r2h"),
    ("orientations", "takes"),
])
def test_a_setting_no_method_takes_fails_before_any_episode(setting, expected):
    with pytest.raises(ConfigError, match=expected):
        plan("r2h", 1, overrides=(setting,))


def test_a_bad_orientation_file_is_refused_naming_it(tmp_path):
    bad = tmp_path / "broken_orientations.json"
    bad.write_text("{not json")
    with pytest.raises(ConfigError, match="broken_orientations.json: not JSON"):
        plan("r2h", 1, overrides=(f"orientations={bad}",))
    with pytest.raises(ConfigError, match="missing.json: cannot read"):
        plan("r2h", 1, overrides=(f"orientations={tmp_path / 'missing.json'}",))
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps({"classes": 3}))
    with pytest.raises(ConfigError, match="wrong.json"):
        plan("r2h", 1, overrides=(f"orientations={wrong}",))


def test_a_results_file_of_other_settings_is_refused_not_resumed(tmp_path, orientations):
    results = tmp_path / "episodes.jsonl"
    default = plan("r2h", 1)
    for trial in default[:3]:
        append_outcome(results, _outcome(trial, trial.overrides))
    assert len(done_keys(results, default)) == 3
    other = plan("r2h", 1, overrides=(f"orientations={orientations}",))
    obs = next(t for t in default if t.policy == "r2h-observation")
    append_outcome(results, _outcome(obs, ()))
    with pytest.raises(ConfigError, match="run with no --set, not with --set orientations=.*another --out"):
        done_keys(results, other)
