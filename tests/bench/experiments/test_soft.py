"""The soft-handover experiments: their plans match the seed's protocol, and reports come from
results files alone."""
import pytest

from handoverkit.bench.experiments import plan, write_report
from handoverkit.bench.experiments.soft import EXP1_OBJECTS, GRID, _policy
from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings, append_outcome
from handoverkit.sim.objects import OBJECTS


def test_the_plans_follow_the_seeds_protocol():
    exp1 = plan("soft-1")
    assert len(exp1) == 15 * 2 * 10 and {t.object for t in exp1} == set(EXP1_OBJECTS)
    exp2 = plan("soft-2")
    assert len(GRID) == 13 and len(exp2) == 3 * 2 * 13 * 2  # 26 attempts per object and strategy
    for t in exp2:  # at most a third of each side
        L, l = sorted(OBJECTS.get(t.object).size_m, reverse=True)[:2]  # noqa: E741  (the paper's L and l)
        assert abs(t.setup.center_error_m[0]) <= l / 3 + 1e-12 and abs(t.setup.center_error_m[1]) <= L / 3 + 1e-12
    assert len({t.key for t in exp2}) == len(exp2)
    with pytest.raises(UnknownNameError):
        plan("soft-9")
    with pytest.raises(ConfigError):
        plan("soft-1", 0)
    assert {t.segmenter for t in exp1} == {"model-free"}
    assert {t.segmenter for t in plan("soft-1", 1, "learned")} == {"learned"}
    with pytest.raises(UnknownNameError, match="model-free"):
        plan("soft-1", 1, "yolo")


def test_the_soft_experiments_take_another_soft_hand_and_only_a_soft_one():
    assert {t.effector for t in plan("soft-1", 1)} == {""}  # the scene's own
    assert {t.effector for t in plan("soft-givers", 1, effector="soft-hand-19")} == {"soft-hand-19"}
    with pytest.raises(ConfigError, match="soft-hand, soft-hand-19"):
        plan("soft-1", 1, effector="parallel-jaw")
    with pytest.raises(ConfigError, match="soft seed's experiments"):
        plan("dex-1", 1, effector="soft-hand-19")
    with pytest.raises(UnknownNameError):
        plan("soft-2", 1, effector="softhand")


def test_the_soft_experiments_take_pipeline_settings_checked_before_any_episode():
    trials = plan("soft-givers", 1, overrides=("preshape=0.5", "approach_tilt_deg=10"))
    assert {t.overrides for t in trials} == {("preshape=0.5", "approach_tilt_deg=10")}
    assert {t.overrides for t in plan("soft-1", 1)} == {()}
    policy = _policy(trials[0])()  # the trial's pipeline is built with them
    assert policy.strategy.config.preshape == 0.5 and policy.strategy.config.approach_tilt_deg == 10.0
    with pytest.raises(ConfigError, match="bogus"):
        plan("soft-1", 1, overrides=("bogus=1",))
    with pytest.raises(ConfigError, match="preshape"):
        plan("soft-1", 1, overrides=("preshape=2",))
    with pytest.raises(ConfigError, match="no pipeline of experiment dex-1 has a field 'preshape'"):
        plan("dex-1", 1, overrides=("preshape=0.5",))


def test_a_report_is_written_from_the_results_file(tmp_path):
    results = tmp_path / "episodes.jsonl"
    for k, trial in enumerate(plan("soft-2", 1)[:6]):
        status = EpisodeStatus.SUCCESS if k % 2 == 0 else EpisodeStatus.GRASP_FAILURE
        append_outcome(results, EpisodeOutcome(
            episode_id=trial.key, scene="open-palm-golf-ball", policy=trial.policy, seed=0, status=status, reason="",
            timings=Timings(), max_human_force_n=3.0,
            metrics={"object": trial.object, "trial": trial.key, "cell": list(trial.setup.cell), "condition": ""}))
    report = write_report("soft-2", results, tmp_path)
    text = report.read_text()
    assert "| golf-ball | soft-open-palm | 3/6 (50 %) | 81 % |" in text
    assert (tmp_path / "soft-2.png").stat().st_size > 1000
