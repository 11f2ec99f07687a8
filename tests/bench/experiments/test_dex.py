"""The dexterous seed's Table II as `dex-1`: its trials, the novel objects as scene objects, and the
report's table (episodes themselves run in tests/pipelines/test_dexterous_ahg.py)."""
import pytest

from handoverkit.bench.experiments import EXPERIMENTS, plan
from handoverkit.bench.experiments.dex import NOVEL, hold_for, table, trial_scene
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings
from handoverkit.sim.objects import OBJECTS


@pytest.fixture(autouse=True)
def _novel_objects_do_not_outlive_the_test(isolated_registries):
    """The trials register the 15 novel objects as scene objects; other tests count the registry."""


def test_the_trials_are_15_novel_objects_by_two_positions():
    trials = plan("dex-1", trials=2)
    assert not any(name in OBJECTS for name in NOVEL)  # registered only when a trial runs
    assert len(NOVEL) == 15 and len(trials) == 15 * 2 * 2
    assert len({t.key for t in trials}) == len(trials)
    assert {t.condition for t in trials} == {"frontal", "lateral"}
    assert all(t.policy == "dexterous-ahg" and t.object in NOVEL for t in trials)
    assert EXPERIMENTS.get("dex-1").default_trials == 20  # the seed's 20 deliveries


@pytest.mark.sim
def test_each_object_gets_a_hold_it_fits(isolated_registries):
    assert hold_for("novel-ball", "frontal") == "multi-finger"
    assert hold_for("novel-box", "frontal") == "open-palm"  # too large for the giver's fingertips
    assert all(name in OBJECTS for name in NOVEL)


@pytest.mark.sim
def test_a_box_or_book_on_the_open_palm_lies_flat_and_stays_there(isolated_registries):
    import numpy as np

    from handoverkit.bench.offers import check_offer
    from handoverkit.core.geometry import quat_to_matrix
    from handoverkit.sim.scene import build_scene

    for obj in ("novel-box", "novel-book"):
        config, hold = trial_scene(obj, "frontal")
        assert hold == "open-palm" and config.giver is not None and config.giver.lay_flat
        R = quat_to_matrix(np.asarray(build_scene(config).placement.object_quat_wxyz, float))
        # the object's shortest extent (its x: 7 cm of the box, 2.4 cm of the book) stands vertical
        assert abs(R[2, 0]) > 0.95, obj
        assert check_offer(config, 0).holds, obj  # stood on end, every seed's offer fell off the palm
    config, _ = trial_scene("novel-ball", "frontal")
    assert config.giver is not None and not config.giver.lay_flat


def _outcome(obj, position, status, t=None, attempts=1):
    return EpisodeOutcome(episode_id=f"{obj}/{position}", scene="s", policy="dexterous-ahg", seed=0, status=status,
                          reason="", timings=Timings(), max_human_force_n=0.0,
                          metrics={"object": obj, "position": position, "time_to_handover_s": t, "attempts": attempts})


def test_the_table_gives_success_time_and_attempts_beside_the_seed():
    outcomes = [_outcome("novel-ball", "frontal", EpisodeStatus.SUCCESS, 10.0),
                _outcome("novel-ball", "frontal", EpisodeStatus.OBJECT_DROP),
                _outcome("novel-ball", "lateral", EpisodeStatus.PLANNING_FAILURE, attempts=0)]
    lines = table(outcomes)
    ball = next(line for line in lines if line.startswith("| novel-ball |"))
    assert "1/2 (50 %) | 10.00 +- 0.00 | 1.00" in ball and "0/1 (0 %) | - | 0.00" in ball
    assert any("83 %" in line and "84 %" in line for line in lines)
    assert any(line.startswith("Statuses:") and "planning_failure 1" in line for line in lines)
    assert not any("before the robot's first approach" in line for line in lines)
    fell = table([*outcomes, _outcome("novel-box", "frontal", EpisodeStatus.OBJECT_DROP, attempts=0)])
    assert any("1 fell before the robot's first approach" in line and "novel-box" in line for line in fell)
