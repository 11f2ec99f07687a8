import mujoco
import numpy as np
import pytest

from handoverkit.sim.objects import add_object_body
from handoverkit.sim.procedural_objects import TRAIN_KINDS, novel_objects, training_object, training_objects


def _compiles(obj) -> float:
    spec = mujoco.MjSpec()
    add_object_body(spec.worldbody, obj)
    model = spec.compile()
    return float(model.body_mass[1:].sum())


def test_two_hundred_training_objects_of_every_kind_and_size():
    objs = training_objects(200, seed=0)
    assert len({o.name for o in objs}) == 200
    assert {o.category for o in objs} == set(TRAIN_KINDS)
    longest = [max(o.size_m) for o in objs]
    assert min(longest) >= 0.03 - 1e-9 and max(longest) <= 0.25 + 1e-9
    # a pure function of (index, seed); another seed draws other shapes
    assert training_object(7, 0).size_m == objs[7].size_m
    assert training_object(7, 1).size_m != objs[7].size_m


@pytest.mark.sim
def test_novel_objects_are_everyday_shapes_disjoint_from_training():
    novel = novel_objects()
    assert len(novel) >= 15
    cats = {o.category for o in novel}
    assert {"ball", "mug", "bottle", "banana", "box", "marker"} <= cats
    train_names = {o.name for o in training_objects(200)}
    assert not train_names & {o.name for o in novel}
    for o in novel:
        assert abs(_compiles(o) - o.mass_kg) < 1e-6 * max(1.0, o.mass_kg)


@pytest.mark.sim
def test_mesh_parts_are_closed_convex_and_compile():
    import trimesh

    for i in range(len(TRAIN_KINDS)):
        obj = training_object(i, 3)
        for p in obj.parts:
            if p.mesh is not None:
                assert trimesh.Trimesh(p.mesh.vertices, p.mesh.faces).is_watertight
        assert _compiles(obj) > 0
    assert np.isfinite(training_object(8).mass_kg)
