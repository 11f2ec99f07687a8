"""UMD's further tool categories for the affordance segmenter's training: each builds, with the
affordances UMD gives it, and the renders can draw them."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.sim.objects import Affordance
from handoverkit.sim.umd_tools import TRAINING_CATEGORIES, UMD_EXTRA_CATEGORIES, tool_instance

EXPECTED = {"pot": {Affordance.WRAP_GRASP, Affordance.CONTAIN}, "saw": {Affordance.CUT}, "shears": {Affordance.CUT},
            "shovel": {Affordance.SUPPORT}, "tenderizer": {Affordance.POUND}, "trowel": {Affordance.SCOOP},
            "turner": {Affordance.SUPPORT}}


@pytest.mark.parametrize("category", UMD_EXTRA_CATEGORIES)
def test_each_category_builds_with_its_affordances(category):
    for seed in range(5):
        model = tool_instance(category, np.random.default_rng(seed))
        affs = {p.affordance for p in model.parts}
        assert EXPECTED[category] <= affs and affs <= EXPECTED[category] | {Affordance.GRASP, Affordance.WRAP_GRASP}
        assert model.category == category and 0.01 < model.mass_kg < 2.0 and max(model.size_m) < 0.6


def test_the_seed_categories_pass_through_and_unknown_ones_are_refused():
    assert tool_instance("mug", np.random.default_rng(0)).category == "mug" and len(TRAINING_CATEGORIES) == 19
    with pytest.raises(ConfigError, match="accepted: bottle"):
        tool_instance("chainsaw", np.random.default_rng(0))
