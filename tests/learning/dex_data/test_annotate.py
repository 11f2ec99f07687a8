import numpy as np
import pytest

from handoverkit.learning.dex_data.annotate import RECORD_FIELDS, AnnotationConfig, annotate_object, surface_points
from handoverkit.learning.dex_data.taxonomy import TAXONOMIES, taxonomy
from handoverkit.sim.objects import ObjectModel, ObjectPart
from handoverkit.sim.procedural_objects import novel_objects

SPHERE = ObjectModel(name="sphere-6cm", category="sphere", source="test",
                     parts=(ObjectPart(name="b", geom_type="sphere", size_m=(0.03,)),), mass_kg=0.1, rgba=(1, 0, 0, 1))


def test_surface_points_lie_on_the_outer_surface_with_outward_normals():
    pts, nrm = surface_points(SPHERE, 64, seed=1)
    assert pts.shape == (64, 3)
    assert np.allclose(np.linalg.norm(pts, axis=1), 0.03, atol=1.5e-3)  # icosphere facets
    assert np.all(np.einsum("ij,ij->i", pts, nrm) > 0)
    pear = next(o for o in novel_objects() if o.category == "pear")  # two overlapping spheres
    p, _ = surface_points(pear, 128)
    inside_both = (np.linalg.norm(p, axis=1) < 0.035 - 1e-3) & (np.linalg.norm(p - [0, 0, 0.045], axis=1) < 0.022 - 1e-3)
    assert not inside_both.any()


@pytest.mark.sim
def test_annotation_records_fields_and_a_held_grasp_on_an_easy_object():
    cfg = AnnotationConfig(points=2, depths_m=(0.02,), rotations=1, taxonomies=("large-wrap",))
    out = annotate_object(SPHERE, 11, cfg)
    assert set(RECORD_FIELDS) <= set(out)
    assert len(out["success"]) == 2
    assert np.all(out["object_id"] == 11) and set(out["point_index"]) == {0, 1}
    assert np.all(out["taxonomy"] == taxonomy("large-wrap").index)
    assert out["hand_pos_m"].shape == (2, 3) and out["hand_quat_wxyz"].shape == (2, 4)
    assert np.allclose(np.linalg.norm(out["hand_quat_wxyz"], axis=1), 1.0)
    assert out["joints_rad"].shape == (2, 20) and out["penetration_m"].shape == (2,)
    assert out["success"].any()


def test_five_taxonomies_have_twenty_joints_within_the_hand_limits():
    from handoverkit.sim.effectors.dexterous import FINGER_JOINTS, THUMB_JOINTS

    limits = [j[0] for j in THUMB_JOINTS] + [j[0] for j in FINGER_JOINTS] * 4
    assert len(TAXONOMIES) == 5
    for t in TAXONOMIES:
        for q in (t.initial, t.final):
            assert all(lo - 1e-9 <= v <= hi + 1e-9 for v, (lo, hi) in zip(q, limits))
    assert [t.thumb for t in TAXONOMIES].count("adduction") == 1
