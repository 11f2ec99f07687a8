"""Suite v2 keeps only the offers that hold: a giver who keeps the object while nobody takes it."""
import json

import pytest

from handoverkit.bench.benchmark import plan_bench
from handoverkit.bench.offers import check_offer
from handoverkit.bench.suite import OFFERS_FILE, suite_scenes

V1 = {s.key: s for s in suite_scenes("v1")}


@pytest.mark.sim
def test_a_long_box_on_the_palm_falls_and_a_golf_ball_stays():
    bad = check_offer(V1["parallel-jaw/side-box-long/open-palm/frontal"].config, 0)
    assert not bad.holds and "left the giver's hand" in bad.reason and bad.shift_m > 0.05
    good = check_offer(V1["soft/golf-ball/open-palm/frontal"].config, 0)
    assert good.holds and good.shift_m < 0.05, good.reason
    assert check_offer(V1["robot-to-human/hammer/receiver-ahead"].config, 0).holds  # no giver


def test_v2_is_v1_with_the_seeds_whose_offers_hold():
    table = json.loads(OFFERS_FILE.read_text())
    assert table["suite"] == "v1" and table["seeds_checked"] >= 2
    v2 = {s.key: s for s in suite_scenes("v2")}
    assert set(v2) <= set(V1)
    for key, s in v2.items():
        if s.config.giver is None:
            assert s.seeds is None  # robot-to-human scenes have no offer to check
        else:
            assert s.seeds and list(s.seeds) == table["offers"][key]
    assert "parallel-jaw/side-box-long/open-palm/frontal" not in v2  # no seed of it holds
    plan = plan_bench("v2", ["soft-open-palm"], seeds=2)
    for job in plan.jobs:
        assert job.spec.seed in v2[job.spec.scene_name].seeds[:2]
