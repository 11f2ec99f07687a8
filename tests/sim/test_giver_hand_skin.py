"""The giver hand's procedural skin: closed, non-degenerate meshes that cover the keypoints, and
visual only (the hand's physics are not touched by it)."""
from __future__ import annotations

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

from collections import Counter

import mujoco
import numpy as np
import pytest

from handoverkit.sim.config import HoldType
from handoverkit.sim.giver import posture_vector
from handoverkit.sim.giver_hand import KNUCKLE_INERTIAL, build_giver_hand
from handoverkit.sim.giver_hand_skin import _meshes, palm_slab, skin_texture, tapered_capsule


@pytest.mark.parametrize("mesh", [tapered_capsule(0.011, 0.008, 0.045, depth=0.86), palm_slab()],
                         ids=["phalanx", "palm"])
def test_skin_meshes_are_closed_outward_and_non_degenerate(mesh):
    verts, faces = mesh
    edges = Counter((int(a), int(b)) for f in faces for a, b in zip(f, np.roll(f, -1)))
    # Watertight and consistently wound: every directed edge once, and its reverse once.
    assert all(n == 1 for n in edges.values())
    assert all((b, a) in edges for a, b in edges)
    v0, v1, v2 = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    cross = np.cross(v1 - v0, v2 - v0)
    assert np.linalg.norm(cross, axis=1).min() > 1e-12
    assert np.einsum("ij,ij->", v0, cross) / 6 > 0  # positive volume: normals face out


def test_every_generated_mesh_is_closed():
    for name, (verts, faces) in _meshes().items():
        assert len(np.unique(faces)) == len(verts), name
        edges = Counter(tuple(sorted(e)) for f in faces for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])))
        assert set(edges.values()) == {2}, name


def test_texture_is_pale_and_subtle():
    tex = skin_texture()
    assert tex.shape == (256, 256, 3) and tex.dtype == np.uint8
    assert 220 < tex.mean() < 255 and tex[..., 0].std() < 12


@pytest.mark.sim
def test_skin_is_visual_only_and_physics_unchanged():
    m = build_giver_hand().compile()
    for g in range(m.ngeom):
        if m.geom_group[g] == 1:
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0, m.geom(g).name
    knuckle = m.body("ffknuckle").id
    assert m.body_mass[knuckle] == pytest.approx(KNUCKLE_INERTIAL["mass"])
    assert m.body_mass[m.body("palm").id] == pytest.approx(0.3)
    assert m.nmesh == len(_meshes())  # no Adroit STL meshes left


@pytest.mark.parametrize("hold", list(HoldType))
@pytest.mark.sim
def test_visible_skin_covers_the_keypoints(hold):
    m = build_giver_hand().compile()
    d = mujoco.MjData(m)
    for jid, v in posture_vector(hold, m).items():
        d.qpos[m.jnt_qposadr[jid]] = v
    mujoco.mj_forward(m, d)
    skin = []
    for g in range(m.ngeom):
        if m.geom_group[g] == 1 and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            a, n = m.mesh_vertadr[m.geom_dataid[g]], m.mesh_vertnum[m.geom_dataid[g]]
            skin.append(m.mesh_vert[a:a + n] @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g])
    skin = np.concatenate(skin)
    for i in range(21):
        nearest = np.linalg.norm(skin - d.site_xpos[m.site(f"kp{i:02d}").id], axis=1).min()
        # Joint keypoints lie inside a finger (about its radius from the surface); fingertips on it.
        assert nearest < (0.004 if i in (4, 8, 12, 16, 20) else 0.016), (hold, i, nearest)
