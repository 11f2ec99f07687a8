"""Rates in `handoverkit report` and the leaderboard: counts and 95 % Wilson intervals, families
never pooled in one row, "-" where there is no value. From made-up outcomes: no episode runs."""
import csv

import pytest

from handoverkit.bench.leaderboard import rows, write_leaderboard
from handoverkit.bench.rates import (
    interval_cell,
    number_cell,
    rate_cell,
    spread_cell,
    statuses_cell,
    success_cell,
    success_pct,
    successes,
    wilson_interval,
)
from handoverkit.bench.report import format_table, plot_outcomes, summarize
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings


def _outcome(policy, family, obj, status, seed=0):
    return EpisodeOutcome(episode_id=f"{family}/{obj}/pinch/frontal/{policy}/{seed}", scene=f"{family}/{obj}/pinch/frontal",
                          policy=policy, seed=seed, status=status, reason="" if status is EpisodeStatus.SUCCESS else "fell",
                          timings=Timings(total_s=3.0, sim_time_s=10.0), max_human_force_n=2.0,
                          metrics={"object": obj, "family": family})


S, D = EpisodeStatus.SUCCESS, EpisodeStatus.OBJECT_DROP
OUTS = [_outcome("fed-hanet-mv", "parallel-jaw", "banana", S), _outcome("fed-hanet-mv", "parallel-jaw", "banana", D, 1),
        _outcome("fed-hanet-mv", "parallel-jaw", "marker", S),
        _outcome("soft-open-palm", "soft", "banana", D), _outcome("soft-open-palm", "soft", "banana", D, 1)]


def test_wilson_intervals_match_the_textbook():
    lo, hi = wilson_interval(1, 2)
    assert lo == pytest.approx(0.0945, abs=1e-4) and hi == pytest.approx(0.9055, abs=1e-4)
    lo, hi = wilson_interval(9, 20)
    assert lo == pytest.approx(0.2582, abs=1e-4) and hi == pytest.approx(0.6579, abs=1e-4)
    assert wilson_interval(0, 2)[0] == 0.0 and wilson_interval(2, 2)[1] == 1.0 and wilson_interval(0, 0) == (0.0, 1.0)
    assert (rate_cell(1, 2), interval_cell(1, 2), rate_cell(0, 0), interval_cell(0, 0)) == ("50 % (1/2)", "9-91 %", "-", "-")
    assert (number_cell(None, 2), number_cell(float("nan"), 2), number_cell(1.234, 1)) == ("-", "-", "1.2")


def test_the_experiments_success_spread_and_status_cells():
    assert successes(OUTS) == 2 and success_cell(OUTS) == "2/5 (40 %)" and success_pct(OUTS) == 40.0
    assert success_cell([]) == "-" and success_pct([]) == 0.0
    assert spread_cell([1.0, 3.0]) == "2.00 +- 1.00" and spread_cell([2.0], 1) == "2.0 +- 0.0" and spread_cell([]) == "-"
    assert statuses_cell(OUTS) == "object_drop 3, success 2" and statuses_cell([]) == ""


def test_report_by_object_splits_families_with_an_all_row_each(tmp_path):
    table = format_table(summarize(OUTS, key="object"), key="object", reasons=True)
    lines = table.splitlines()
    assert lines[0].split()[:6] == ["object", "family", "n", "success", "95", "%"]
    banana = [line.split() for line in lines if line.startswith("banana")]
    assert [b[1] for b in banana] == ["parallel-jaw", "soft"]  # one object, two families: two rows
    assert banana[0][2:7] == ["2", "50", "%", "(1/2)", "9-91"] and banana[1][2:7] == ["2", "0", "%", "(0/2)", "0-66"]
    alls = [line.split() for line in lines if line.startswith("ALL")]
    assert [a[1] for a in alls] == ["parallel-jaw"] and alls[0][2:6] == ["3", "67", "%", "(2/3)"]  # soft has one row
    assert " nan" not in table  # (banana has one)
    assert next(line for line in lines if line.startswith("marker")).endswith(" -")  # no failure, no reason: "-"
    one_family = format_table(summarize(OUTS[:3], key="object"), key="object")
    assert "family" not in one_family.splitlines()[0]
    plot_outcomes(summarize(OUTS, key="object"), tmp_path / "o.png", key="object")
    assert (tmp_path / "o.png").stat().st_size > 1000


def test_the_leaderboard_gives_a_row_per_pipeline_and_family_with_counts_and_intervals(tmp_path):
    mixed = [*OUTS, _outcome("fed-hanet-mv", "soft", "banana", D)]  # a pipeline on another family's scenes
    table = rows(mixed)
    assert [(r["pipeline"], r["family"], r["episodes"], r["successes"]) for r in table] == [
        ("fed-hanet-mv", "parallel-jaw", 3, 2), ("fed-hanet-mv", "soft", 1, 0), ("soft-open-palm", "soft", 2, 0)]
    report = write_leaderboard(mixed, tmp_path, "t").read_text()
    assert "| fed-hanet-mv | parallel-jaw | 3 | 67 % (2/3) | 21-94 % | 0 % (0) | 33 % (1) |" in report
    assert "| soft-open-palm | soft | 2 | 0 % (0/2) | 0-66 % |" in report
    assert " nan" not in report
    with (tmp_path / "leaderboard.csv").open() as f:
        got = list(csv.DictReader(f))
    assert got[0]["successes"] == "2" and float(got[0]["success_ci95_low"]) == pytest.approx(0.2077, abs=1e-4)
    assert got[2]["time_to_handover_s"] == ""  # no handover to time: an empty cell, not nan
    assert (tmp_path / "leaderboard.png").stat().st_size > 1000


def test_the_experiments_count_cell_gives_the_count_and_the_share():
    from handoverkit.bench.rates import count_cell

    assert count_cell(9, 20) == "9/20 (45 %)" and count_cell(1, 3, 1) == "1/3 (33.3 %)" and count_cell(0, 0) == "-"
