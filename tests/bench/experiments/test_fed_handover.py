"""The parallel-jaw seed's user study as an experiment: its plan follows the seed's protocol, one
trial runs through the real pipeline, and the report is made from the results file alone."""
from dataclasses import asdict

import numpy as np
import pytest

from handoverkit.bench.experiments import plan, write_report
from handoverkit.bench.experiments.fed_handover import (
    HOLDS,
    METHODS,
    OBJECTS,
    ONE_SIDE,
    offer,
    run_fed_trial,
)
from handoverkit.cli.main import main
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings, append_outcome
from handoverkit.sim.objects import OBJECTS as REGISTERED


def test_settings_reach_the_pipeline_they_name_and_not_the_oracle():
    from handoverkit.bench.policies import POLICIES
    from handoverkit.core.errors import ConfigError

    trials = plan("fed-handover", 1, overrides=("fed-hanet-mv:hand_clearance_m=0.015", "top_k=12"))
    by_policy = {t.policy: t.overrides for t in trials}
    assert by_policy == {"fed-hanet-mv": ("hand_clearance_m=0.015", "top_k=12"), "fed-hanet-fpp": ("top_k=12",),
                         "oracle-parallel-jaw": ()}
    mv = POLICIES.get("fed-hanet-mv").build(overrides=by_policy["fed-hanet-mv"])
    assert mv.strategy.config.hand_clearance_m == 0.015 and mv.strategy.config.top_k == 12
    with pytest.raises(ConfigError, match="oracle-parallel-jaw is not among"):
        plan("fed-handover", 1, overrides=("oracle-parallel-jaw:top_k=3",))


def test_the_plan_is_the_seeds_study():
    trials = plan("fed-handover")
    assert len(OBJECTS) == 16 and len(ONE_SIDE) == 6 and all(o in REGISTERED for o in OBJECTS)
    assert len(trials) == 16 * 2 * 3 * 2 and len({t.key for t in trials}) == len(trials)
    # Both modes see the same offer, so FPP and MV are compared on the same scenes.
    by_cell: dict[tuple, set] = {}
    for t in trials:
        by_cell.setdefault((t.object, t.condition, t.key.rsplit("/", 1)[1]), set()).add((t.seed, t.setup))
    assert all(len(v) == 1 for v in by_cell.values())
    assert {t.condition for t in trials} == set(HOLDS) and {t.policy for t in trials} == set(METHODS)
    assert HOLDS == ("pinch", "multi-finger")  # every object held in the fingers, the boxes by one end
    reach = [np.hypot(*offer(s).object_position_m[:2]) for s in range(200)]
    assert min(reach) < 0.55 < max(reach)  # some offers are near, some past the comfortable reach


@pytest.mark.episode
@pytest.mark.sim
def test_one_trial_runs_the_real_pipeline():
    trial = next(t for t in plan("fed-handover", 1) if t.key == "fed-hanet-mv/side-box-long/pinch/0")
    outcome = run_fed_trial(trial, 10.0)
    assert outcome.policy == "fed-hanet-mv" and outcome.metrics["object"] == "side-box-long"
    assert isinstance(outcome.metrics["no_finger_pinched"], bool) and isinstance(outcome.metrics["hand_in"], bool)
    assert outcome.metrics["offer"] == asdict(trial.setup)
    outcome.to_json()  # the metrics are plain JSON


def test_the_report_beside_the_seed(tmp_path):
    results = tmp_path / "episodes.jsonl"
    for k, t in enumerate(plan("fed-handover", 1)[:12]):
        append_outcome(results, EpisodeOutcome(
            episode_id=t.key, scene="pinch-banana", policy=t.policy, seed=t.seed,
            status=EpisodeStatus.SUCCESS if k % 2 else EpisodeStatus.GRASP_FAILURE, reason="",
            timings=Timings(sim_time_s=20.0), max_human_force_n=5.0,
            metrics={"trial": t.key, "object": t.object, "hold": t.condition, "hand_in": k == 1,
                     "no_finger_pinched": True}))
    text = write_report("fed-handover", results, tmp_path).read_text()
    assert "| fed-hanet-fpp | 2/4 (50.0 %) | 96.5 % | 20.0 | 48.2 |" in text
    assert "| oracle-parallel-jaw | 2/4 (50.0 %) | - |" in text
    assert "| hold:pinch |" in text and (tmp_path / "fed-handover.png").exists()


def test_offline_experiments_are_handoverkit_experiments(tmp_path, capsys):
    assert main(["experiment", "fed-compare", "--out", str(tmp_path), "--model", "justaname"]) == 2
    assert "NAME=REF" in capsys.readouterr().err
    assert main(["experiment", "soft-9"]) == 2
    err = capsys.readouterr().err
    assert "fed-train" in err and "fed-handover" in err and "Traceback" not in err
