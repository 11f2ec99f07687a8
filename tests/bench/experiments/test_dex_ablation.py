"""The dexterous seed's ablation (Table IV) and planner comparison (Table V): their plans, their
report tables beside the seed's, and one short episode with the analytic planner."""
import time
from dataclasses import replace

import pytest

from handoverkit.bench.experiments import EXPERIMENTS, plan
from handoverkit.bench.experiments import dex_ablation as abl
from handoverkit.bench.experiments.base import Trial
from handoverkit.bench.experiments.dex import NOVEL
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings
from handoverkit.pipelines.dexterous.config import DexterousAhgConfig


@pytest.fixture(autouse=True)
def _novel_objects_do_not_outlive_the_test(isolated_registries):
    """The trials register the 15 novel objects as scene objects; other tests count the registry."""


def test_both_experiments_are_registered_with_the_seeds_six_deliveries():
    assert EXPERIMENTS.get("dex-ablation").default_trials == 6
    assert EXPERIMENTS.get("dex-compare").default_trials == 6


def test_the_ablation_plans_the_runnable_variants_on_every_novel_object():
    trials = plan("dex-ablation", 2)
    assert {t.condition for t in trials} == {"full", "low-camera", "3-tax", "w-noise", "low-camera-w-noise", "rrt-star"}
    assert len(trials) == 6 * len(NOVEL) * 2 and len({t.key for t in trials}) == len(trials)
    assert {t.object for t in trials} == set(NOVEL) and {t.seed for t in trials} == {0, 1}
    assert all(t.experiment == "dex-ablation" and t.policy == "dexterous-ahg" for t in trials)
    compare = plan("dex-compare", 1)
    assert {t.condition for t in compare} == {"ahg", "analytic", "cvae", "ahg-sim", "ahg-sim200"}
    assert len(compare) == 5 * len(NOVEL)


def test_every_variants_changes_make_a_valid_configuration():
    for changes, *_ in (*abl.ABLATION.values(), *abl.COMPARE.values()):
        if changes is not None:
            DexterousAhgConfig(**changes)
    assert abl.ABLATION["3-tax"][0] == {"taxonomies": ("parallel-extension", "pen-pinch", "precision-sphere")}


def test_a_variant_that_cannot_run_says_why(monkeypatch):
    monkeypatch.setitem(abl.ABLATION, "hgc", (None, "no HGC-Net weights here", 0.7, 19.86))
    with pytest.raises(ConfigError, match="no HGC-Net weights"):
        abl.run_variant_trial(Trial("hgc/novel-ball/0", "dexterous-ahg", "novel-ball", 0, condition="hgc"), 30.0)
    row = next(line for line in EXPERIMENTS.get("dex-ablation").table([]) if line.startswith("| hgc |"))
    assert "not run" in row


def _outcome(variant, obj, status, released=None, events=()):
    return EpisodeOutcome(episode_id=f"{variant}-{obj}", scene="dexterous-ur5e-tennis-ball", policy="dexterous-ahg",
                          seed=0, status=status, reason="", timings=Timings(), max_human_force_n=0.0,
                          metrics={"variant": variant, "trial": f"{variant}/{obj}/0", "object": obj,
                                   "time_to_handover_s": released}, events=list(events))


def test_the_tables_give_each_row_beside_the_seeds():
    outcomes = [_outcome("full", "novel-ball", EpisodeStatus.SUCCESS, 12.0, [(0.5, "approach"), (7.0, "lift")]),
                _outcome("full", "novel-can", EpisodeStatus.GRASP_FAILURE),
                _outcome("low-camera", "novel-ball", EpisodeStatus.PERCEPTION_FAILURE)]
    lines = EXPERIMENTS.get("dex-ablation").table(outcomes)
    row = {line.split("|")[1].strip(): line for line in lines if line.startswith("| ")}
    assert "| 1/2 | 1/2 |" in row["full"]  # approached, lifted
    assert "1/2 (50 %)" in row["full"] and "12.00 +- 0.00" in row["full"] and "83.33 %" in row["full"]
    assert "0/1 (0 %)" in row["low-camera"] and "perception_failure 1" in row["low-camera"] and "64.44 %" in row["low-camera"]
    assert "82.22 %" in row["w-noise"] and "70.00 %" in row["rrt-star"] and "| - |" in row["rrt-star"]
    assert "| - |" in row["3-tax"]  # planned, no episode yet
    lines = EXPERIMENTS.get("dex-compare").table([replace(o, metrics={**o.metrics, "variant": "analytic"})
                                                  for o in outcomes[:2]])
    assert any(line.startswith("| analytic |") and "1/2" in line for line in lines)
    assert any("HGC-Net" in line for line in lines)


@pytest.mark.episode
@pytest.mark.sim
def test_one_episode_with_the_analytic_planner_reaches_a_judged_end():
    """The analytic planner's grasps flow through the unchanged filter, IK, path and closure."""
    t0 = time.perf_counter()
    out = abl.run_variant_trial(Trial("analytic/novel-apple/0", "dexterous-ahg", "novel-apple", 0,
                                      condition="analytic"), 30.0)
    assert out.metrics["variant"] == "analytic" and out.metrics["hold"] == "multi-finger"
    phases = [e for _, e in out.events]
    assert "approach" in phases, (out.status, out.reason)  # it planned a grasp and moved
    assert any(e.startswith("grasp: ") and e.split()[1] in {"parallel-extension", "pen-pinch", "palmar-pinch",
                                                            "precision-sphere", "large-wrap"} for e in phases)
    assert time.perf_counter() - t0 < 120
