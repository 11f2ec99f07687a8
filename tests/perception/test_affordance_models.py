"""The shipped labelled model clouds: one per robot-to-human object, on its parts' surfaces, with
each part's affordance; the seed's sources; clear errors for missing or corrupt files."""
import json
import zipfile

import numpy as np
import pytest

from handoverkit.core.affordance import R2H_CATEGORIES, affordance_id
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import quat_to_matrix
from handoverkit.perception.affordance_models import (
    DEFAULT_MODELS_PATH,
    OBSERVATION_SOURCES,
    RULE_SOURCES,
    LabelledCloud,
    load_affordance_models,
    save_affordance_models,
)
from handoverkit.sim.objects import OBJECTS

MODELS = load_affordance_models()
R2H_OBJECTS = [n for n in OBJECTS.names() if OBJECTS.get(n).category in R2H_CATEGORIES]


def test_the_file_is_small_and_holds_every_robot_to_human_object_and_source():
    assert DEFAULT_MODELS_PATH.stat().st_size < 1_000_000
    assert {OBJECTS.get(n).category for n in R2H_OBJECTS} == set(R2H_CATEGORIES)
    for key in (*R2H_OBJECTS, *RULE_SOURCES, *OBSERVATION_SOURCES):
        assert isinstance(MODELS[key], LabelledCloud), key
    assert len(OBSERVATION_SOURCES) == 7 and len(RULE_SOURCES) == 2
    assert MODELS["rule:container"].category == "cup" and MODELS["rule:grasp"].category == "generic"


def _distance_to_part(part, points):
    """Distance of object-frame points to the part's surface (boxes, cylinders, capsules, ellipsoids)."""
    R, t = quat_to_matrix(np.array(part.quat_wxyz)), np.asarray(part.pos_m)
    p, s = (points - t) @ R, np.asarray(part.size_m)
    if part.geom_type == "box":
        q = np.abs(p) - s
        return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
    if part.geom_type == "ellipsoid":
        return np.abs(np.linalg.norm(p / s, axis=1) - 1) * s.min()
    if part.geom_type == "cylinder":
        d = np.stack([np.linalg.norm(p[:, :2], axis=1) - s[0], np.abs(p[:, 2]) - s[1]], axis=1)
        return np.minimum(d.max(axis=1), 0) + np.linalg.norm(np.maximum(d, 0), axis=1)
    z = np.clip(p[:, 2], -s[1], s[1])  # capsule
    return np.linalg.norm(p - np.stack([0 * z, 0 * z, z], axis=1), axis=1) - s[0]


@pytest.mark.parametrize("name", R2H_OBJECTS)
def test_points_lie_on_their_labelled_part_with_unit_normals(name):
    cloud, model = MODELS[name], OBJECTS.get(name)
    assert 1000 <= len(cloud.points_m) <= 3000 and cloud.category == model.category
    assert np.allclose(np.linalg.norm(cloud.normals, axis=1), 1.0, atol=1e-6)
    assert cloud.label_set == {affordance_id(p.affordance.value) for p in model.parts if p.visible}
    for label in cloud.label_set:  # every point is on the surface of a part with its label
        pts = cloud.points_m[cloud.labels == label]
        parts = [p for p in model.parts if affordance_id(p.affordance.value) == label]
        d = np.min([np.abs(_distance_to_part(p, pts)) for p in parts], axis=0)
        assert np.percentile(d, 99) < 5e-4, (name, label)
    lo, hi = np.array(model.center_m) - np.array(model.size_m) / 2, np.array(model.center_m) + np.array(model.size_m) / 2
    assert np.all(cloud.points_m > lo - 1e-4) and np.all(cloud.points_m < hi + 1e-4)


def test_tools_have_the_handle_at_minus_x():
    for name in ("hammer", "knife", "ladle", "mallet", "scissors", "scoop", "spatula", "spoon", "generic-tool"):
        c = MODELS[name]
        assert c.points_m[c.labels == 1, 0].mean() < c.points_m[c.labels != 1, 0].mean(), name


def test_save_and_load_round_trip(tmp_path):
    c = MODELS["hammer"]
    path = tmp_path / "m.npz"
    save_affordance_models(path, {"hammer": c}, {k: "hammer" for k in (*RULE_SOURCES, *OBSERVATION_SOURCES)})
    back = load_affordance_models(path)
    assert np.allclose(back["hammer"].points_m, c.points_m, atol=1e-6)
    assert np.array_equal(back["hammer"].labels, c.labels) and back["rule:grasp"].name == "hammer"


def test_missing_and_corrupt_files_raise_one_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="no affordance model file at .*make_affordance_models"):
        load_affordance_models(tmp_path / "none.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ConfigError, match="bad.npz: not a valid affordance model file"):
        load_affordance_models(bad)
    other = tmp_path / "other.npz"
    np.savez(other, meta=np.frombuffer(json.dumps({"format": "x"}).encode(), dtype=np.uint8))
    with pytest.raises(ConfigError, match="format is not"):
        load_affordance_models(other)
    partial = tmp_path / "partial.npz"
    save_affordance_models(partial, {"hammer": MODELS["hammer"]}, {"rule:grasp": "hammer"})
    with pytest.raises(ConfigError, match="sources missing: rule:container"):
        load_affordance_models(partial)
    with zipfile.ZipFile(partial) as z:
        names = [n for n in z.namelist() if n != "hammer/labels.npy"]
        arrays = {n[:-4]: np.load(z.open(n)) for n in names}
    np.savez(partial, **arrays)
    with pytest.raises(ConfigError, match="missing entry"):
        load_affordance_models(partial)


def test_a_cloud_rejects_bad_arrays():
    with pytest.raises(ConfigError, match="labels"):
        LabelledCloud(points_m=np.zeros((3, 3)), normals=np.zeros((3, 3)), labels=np.zeros(3, np.uint8), name="x",
                      category="cup")
