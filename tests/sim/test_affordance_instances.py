"""Random category instances: labelled as the registered objects, varied, reproducible, split apart."""
import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import mujoco
import numpy as np
import pytest

from handoverkit.core.affordance import R2H_CATEGORIES
from handoverkit.core.errors import ConfigError
from handoverkit.sim.affordance_instances import category_instance, instance_rng
from handoverkit.sim.objects import OBJECTS, add_object_body

REGISTERED = {o.category: o for o in (OBJECTS.get(n) for n in OBJECTS.names()) if o.source == "affordance category"}


@pytest.mark.parametrize("category", R2H_CATEGORIES)
def test_instances_carry_the_registered_affordances_and_vary(category):
    models = [category_instance(category, instance_rng("train", i)) for i in range(6)]
    expected = {p.affordance for p in REGISTERED[category].parts}
    for m in models:
        assert m.category == category and {p.affordance for p in m.parts} == expected
        assert 0.005 < max(m.size_m) < 0.45  # hand-held sizes
    sizes = np.array([m.size_m for m in models])
    assert np.ptp(sizes, axis=0).max() > 0.01  # shapes differ by more than a centimetre
    assert len({m.rgba for m in models}) == len(models)


def test_same_seed_same_instance_and_test_split_differs():
    a = category_instance("mug", instance_rng("train", 3))
    b = category_instance("mug", instance_rng("train", 3))
    c = category_instance("mug", instance_rng("test", 3))
    assert a == b and a != c


@pytest.mark.sim
def test_every_category_compiles_in_mujoco():
    spec = mujoco.MjSpec()
    for k, cat in enumerate(R2H_CATEGORIES):
        add_object_body(spec.worldbody, category_instance(cat, instance_rng("test", k)), name=f"o{k}", pos_m=(k, 0, 0))
    model = spec.compile()
    assert model.nbody == len(R2H_CATEGORIES) + 1


def test_unknown_category_and_split_name_the_accepted_ones():
    with pytest.raises(ConfigError, match="accepted: bottle, bowl, cup"):
        category_instance("teapot", np.random.default_rng(0))
    with pytest.raises(ConfigError, match="accepted: train, test"):
        instance_rng("val", 0)
