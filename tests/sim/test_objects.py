"""The object registry: paper sizes and masses, affordance labels, and that every object rests stably."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.geometry import euler_xyz_to_quat, quat_to_matrix
from handoverkit.sim.objects import (
    OBJECTS,
    Affordance,
    ObjectModel,
    ObjectPart,
    add_object_body,
    primitive_half_extents,
)

# Table I of the soft-handover paper: sizes in cm (compared as sorted extents) and masses in g.
# None: the paper's size is not the resting bounding box (a curved banana, a heaped chain).
TABLE_I = {
    "banana": (None, 66), "yellow-lego": ((3.2, 4.3, 3.2), 12.7), "blue-lego": ((9.6, 3.2, 4.3), 26.9),
    "clamps": ((9, 11.5, 2.7), 59), "tennis-ball": ((6.47,) * 3, 58), "badge-holder": ((8, 9.7, 0.2), 25),
    "soft-dice": ((5.5,) * 3, 9), "smarties": ((1.8, 1.8, 22.8), 12), "toy-plush": ((10, 12, 12), 50),
    "plastic-chain": (None, 98), "golf-ball": ((4.27,) * 3, 46), "green-cup": ((6.5, 6.5, 6.7), 15.1),
    "pink-lego": ((3.2, 2.3, 6.4), 12.8), "marker": ((1.15, 1.15, 13.7), 10),
    "foam-brick": ((3, 2.7, 16.6), 8.7), "lime": ((5, 5, 6.7), 70), "red-cup": ((7.5, 7.5, 6.8), 21),
    "box": ((4, 7, 10.5), 27), "orange": ((7.3,) * 3, 47),
}
CATEGORIES = {"bottle", "bowl", "cup", "hammer", "knife", "ladle", "mallet", "mug", "scissors", "scoop",
              "spatula", "spoon"}
LONG_TOOLS = ["hammer", "knife", "ladle", "mallet", "scissors", "scoop", "spatula", "spoon"]
_TYPE_NAMES = {int(getattr(mujoco.mjtGeom, "mjGEOM_" + t.upper())): t
               for t in ("box", "sphere", "capsule", "cylinder", "ellipsoid")}


def _by_source(source: str) -> list[ObjectModel]:
    return [OBJECTS.get(n) for n in OBJECTS.names() if OBJECTS.get(n).source == source]


def _scene_with(obj: ObjectModel) -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.002
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.01])
    add_object_body(spec.worldbody, obj, pos_m=(0.0, 0.0, obj.bottom_offset_m))
    model = spec.compile()
    return model, mujoco.MjData(model)


def test_registry_holds_every_required_object():
    assert len(OBJECTS) >= 33
    assert {o.name for o in _by_source("soft-handover table I")} == set(TABLE_I)
    assert {o.category for o in _by_source("affordance category")} == CATEGORIES
    assert len(_by_source("one-side box")) >= 2
    assert {o.source for o in map(OBJECTS.get, OBJECTS.names())} == {
        "soft-handover table I", "affordance category", "one-side box"}


def test_unknown_name_lists_accepted_names():
    with pytest.raises(UnknownNameError, match="tennis-ball"):
        OBJECTS.get("teapot")


@pytest.mark.parametrize("name", list(TABLE_I))
def test_table_i_sizes_and_masses_match_the_paper(name):
    dims_cm, mass_g = TABLE_I[name]
    obj = OBJECTS.get(name)
    assert obj.mass_kg == pytest.approx(mass_g / 1000)
    extents_cm = sorted(100 * v for v in obj.size_m)
    if dims_cm is not None:
        assert extents_cm == pytest.approx(sorted(dims_cm), abs=0.1)
    elif name == "banana":
        assert extents_cm[-1] == pytest.approx(19, abs=0.1) and extents_cm[0] == pytest.approx(3.6, abs=0.1)
    else:  # the chain's rigid heap should fit a hand, about 10 cm across
        assert 8 <= extents_cm[-1] <= 12


def test_affordance_labels():
    tools = _by_source("affordance category")
    for obj in tools:
        assert {p.affordance for p in obj.parts} & {Affordance.GRASP, Affordance.WRAP_GRASP}, obj.name
    assert {p.affordance for o in tools for p in o.parts} == set(Affordance)

    def affordances(name):
        return {p.affordance for p in OBJECTS.get(name).parts}
    assert Affordance.POUND in affordances("hammer") and Affordance.POUND in affordances("mallet")
    assert Affordance.CUT in affordances("knife") and Affordance.CUT in affordances("scissors")
    assert {Affordance.SCOOP, Affordance.CONTAIN} <= affordances("ladle")
    assert Affordance.SCOOP in affordances("spoon") and Affordance.SCOOP in affordances("scoop")
    assert Affordance.SUPPORT in affordances("spatula")
    assert Affordance.CONTAIN in affordances("mug") and Affordance.CONTAIN in affordances("bowl")
    assert {p.affordance for p in OBJECTS.get("mug").parts if p.name.startswith("handle")} == {Affordance.GRASP}


@pytest.mark.parametrize("name", LONG_TOOLS)
def test_long_tools_lie_along_x_with_the_handle_at_negative_x(name):
    obj = OBJECTS.get(name)
    size = obj.size_m
    assert size[0] == max(size)
    handles = [p.pos_m[0] for p in obj.parts if p.affordance is Affordance.GRASP and p.name != "pivot"]
    working = [p.pos_m[0] for p in obj.parts if p.affordance not in (Affordance.GRASP, Affordance.WRAP_GRASP)]
    assert np.mean(handles) < 0 < np.mean(working)


def test_one_side_boxes_fit_an_8cm_gripper_one_way_only():
    for obj in _by_source("one-side box"):
        assert sum(v < 0.08 for v in obj.size_m) == 1, obj.name


def test_dark_or_shiny_flags():
    assert OBJECTS.get("badge-holder").dark_or_shiny and OBJECTS.get("clamps").dark_or_shiny
    assert not OBJECTS.get("tennis-ball").dark_or_shiny and not OBJECTS.get("soft-dice").dark_or_shiny


@pytest.mark.parametrize("name", OBJECTS.names())
@pytest.mark.sim
def test_object_rests_on_the_floor(name):
    obj = OBJECTS.get(name)
    model, data = _scene_with(obj)
    body = model.body("object").id
    assert model.body_mass[body] == pytest.approx(obj.mass_kg, rel=0.01)
    for _ in range(500):  # 1 s
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    lowest = min(
        data.geom_xpos[g][2] - primitive_half_extents(_TYPE_NAMES[model.geom_type[g]], model.geom_size[g],
                                                      data.geom_xmat[g].reshape(3, 3))[2]
        for g in range(model.ngeom) if model.geom_bodyid[g] == body)
    assert lowest > -0.01
    assert np.linalg.norm(data.qvel[:3]) < 0.5 and np.linalg.norm(data.qvel[3:]) < 10.0


@pytest.mark.sim
def test_add_object_body_names_pose_and_colour():
    mug, ball = OBJECTS.get("mug"), OBJECTS.get("tennis-ball")
    spec = mujoco.MjSpec()
    add_object_body(spec.worldbody, mug, name="cup_a", pos_m=(0.1, 0.2, 0.3))
    add_object_body(spec.worldbody, ball, name="ball", rgba=(1, 0, 0, 1))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert model.joint("cup_a_free").type == mujoco.mjtJoint.mjJNT_FREE
    assert {model.geom(g).name for g in range(model.ngeom) if model.geom_bodyid[g] == model.body("cup_a").id} == {
        f"cup_a/{p.name}" for p in mug.parts}
    np.testing.assert_allclose(data.site("cup_a/center").xpos, np.add((0.1, 0.2, 0.3), mug.center_m), atol=1e-9)
    np.testing.assert_allclose(model.geom("ball/ball").rgba, (1, 0, 0, 1))
    geom = model.geom("cup_a/handle-top")
    assert geom.condim[0] == 4
    np.testing.assert_allclose(geom.friction, (1.0, 0.01, 0.001))


def _sampled_half_extents(geom_type, size, R, n=4000):
    """Brute-force bound from points on the primitive's surface."""
    rng = np.random.default_rng(0)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if geom_type == "box":
        pts = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size
    elif geom_type == "sphere":
        pts = u * size[0]
    elif geom_type == "ellipsoid":
        pts = u * size
    else:
        r, h = size
        t = np.linspace(0, 2 * math.pi, n)
        ring = np.stack([np.cos(t), np.sin(t), np.zeros(n)], 1)
        pts = (np.concatenate([u * r + [0, 0, h], u * r - [0, 0, h]]) if geom_type == "capsule"
               else np.concatenate([ring * r + [0, 0, h], ring * r - [0, 0, h]]))
    return np.abs(pts @ R.T).max(axis=0)


@pytest.mark.parametrize("geom_type,size", [
    ("box", (0.03, 0.01, 0.02)), ("sphere", (0.02,)), ("capsule", (0.01, 0.04)), ("cylinder", (0.02, 0.05)),
    ("ellipsoid", (0.03, 0.01, 0.02))])
def test_primitive_half_extents_are_tight(geom_type, size):
    R = quat_to_matrix(euler_xyz_to_quat(0.4, -0.9, 1.3))
    exact = primitive_half_extents(geom_type, size, R)
    sampled = _sampled_half_extents(geom_type, np.array(size), R)
    assert np.all(sampled <= exact + 1e-12)
    np.testing.assert_allclose(sampled, exact, rtol=2e-3)


def test_bounding_box_of_a_rotated_part():
    lying = ObjectModel(name="t", category="t", source="one-side box", mass_kg=0.1, rgba=(1, 1, 1, 1), parts=(
        ObjectPart(name="rod", geom_type="cylinder", size_m=(0.01, 0.05), pos_m=(0.0, 0.0, 0.02),
                   quat_wxyz=(math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0)),))
    np.testing.assert_allclose(lying.size_m, (0.1, 0.02, 0.02), atol=1e-12)
    assert lying.bottom_offset_m == pytest.approx(-0.01)
    np.testing.assert_allclose(lying.center_m, (0, 0, 0.02), atol=1e-12)


def test_bad_parts_are_rejected():
    with pytest.raises(ConfigError):
        ObjectPart(name="p", geom_type="mesh", size_m=(0.1,))
    with pytest.raises(ConfigError):
        ObjectPart(name="p", geom_type="capsule", size_m=(0.1,))
    with pytest.raises(ConfigError):
        ObjectModel(name="o", category="c", source="one-side box", mass_kg=0.1, rgba=(1, 1, 1, 1),
                    parts=(ObjectPart(name="p", geom_type="sphere", size_m=(0.1,)),) * 2)
