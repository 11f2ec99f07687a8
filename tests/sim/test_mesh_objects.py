"""Objects from a user's mesh file: loading, scaling, the convex pieces, scenes that hold them, bad input."""
from __future__ import annotations

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.spatial import ConvexHull

from handoverkit.core.errors import ConfigError
from handoverkit.sim.mesh_objects import mesh_object
from handoverkit.sim.objects import OBJECTS, Affordance, MeshGeometry, ObjectModel, ObjectPart, add_object_body
from handoverkit.sim.scene import TABLE_TOP_M, build_scene
from handoverkit.sim.scenes import compose
from handoverkit.sim.world import SimWorld


def write_obj(path: Path, vertices, faces) -> Path:
    lines = ["# written by the test"] + [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def box_mesh(sx: float, sy: float, sz: float, offset=(0.0, 0.0, 0.0)):
    v = np.array([[x, y, z] for x in (0, sx) for y in (0, sy) for z in (0, sz)], float) + offset
    f = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    return v, f


def open_cup_mesh(r_top=40.0, r_bottom=30.0, height=90.0, n=24):
    """A flared cup in millimetres: a bottom disc and a single-sided wall, open at the top (not watertight)."""
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = np.vstack([np.c_[r_bottom * np.cos(th), r_bottom * np.sin(th), np.zeros(n)],
                   np.c_[r_top * np.cos(th), r_top * np.sin(th), np.full(n, height)], [[0.0, 0.0, 0.0]]])
    f = []
    for i in range(n):
        j = (i + 1) % n
        f += [[i, j, n + j], [i, n + j, n + i], [2 * n, j, i]]
    return v, f


@pytest.fixture(autouse=True)
def _isolated(monkeypatch, tmp_path):
    """Objects registered here stay here, and decompositions are cached in the test's folder."""
    monkeypatch.setattr(OBJECTS, "_entries", dict(OBJECTS._entries))
    monkeypatch.setenv("HANDOVERKIT_CACHE_DIR", str(tmp_path / "cache"))


@pytest.fixture(scope="module")
def cup(tmp_path_factory) -> ObjectModel:
    path = write_obj(tmp_path_factory.mktemp("cup") / "Open Cup.obj", *open_cup_mesh())
    return mesh_object(path, size_m=0.09, mass_kg=0.12, affordance=Affordance.WRAP_GRASP, max_pieces=12, cache=False)


def _pieces(obj: ObjectModel) -> list[ObjectPart]:
    return [p for p in obj.parts if p.collides]


def _compiled(obj: ObjectModel) -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.01])
    add_object_body(spec.worldbody, obj, pos_m=(0.0, 0.0, obj.bottom_offset_m))
    return spec.compile()


@pytest.mark.sim
def test_box_is_centred_at_its_size_with_one_convex_piece(tmp_path):
    path = write_obj(tmp_path / "crate.obj", *box_mesh(0.05, 0.07, 0.1, offset=(0.3, -0.2, 1.0)))
    obj = mesh_object(path, mass_kg=0.2)
    assert obj.name == "crate" and obj.source == "mesh file"
    assert obj.size_m == pytest.approx((0.05, 0.07, 0.1))
    assert obj.center_m == pytest.approx((0, 0, 0), abs=1e-9)
    assert obj.bottom_offset_m == pytest.approx(0.05)
    visual = [p for p in obj.parts if p.visible]
    assert len(visual) == 1 and not visual[0].collides and visual[0].geom_type == "mesh"
    assert len(visual[0].mesh.faces) == 12  # closed: drawn one-sided, as in the file
    assert len(_pieces(obj)) == 1  # convex already: V-HACD keeps it whole
    model = _compiled(obj)
    assert model.body("object").mass[0] == pytest.approx(0.2, rel=1e-4)
    assert model.nmesh == 2
    piece = model.geom("object/piece-0")
    assert piece.type == mujoco.mjtGeom.mjGEOM_MESH and piece.group == 3 and piece.rgba[3] == 0
    assert model.geom("object/visual").contype == 0 and model.geom("object/visual").conaffinity == 0


def test_scaled_to_size_m_keeps_proportions(tmp_path):
    path = write_obj(tmp_path / "brick.obj", *box_mesh(20.0, 40.0, 80.0))  # millimetres
    obj = mesh_object(path, size_m=0.16, decomposition="hull")
    assert obj.size_m == pytest.approx((0.04, 0.08, 0.16))


def test_stl_file_loads(tmp_path):
    import trimesh

    path = tmp_path / "block.stl"
    v, f = box_mesh(0.04, 0.04, 0.06)
    trimesh.Trimesh(v, f).export(path)  # binary STL
    assert mesh_object(path, decomposition="hull").size_m == pytest.approx((0.04, 0.04, 0.06))


@pytest.mark.sim
def test_open_cup_decomposes_into_pieces_that_leave_its_inside_free(cup):
    assert cup.name == "open-cup"
    assert cup.size_m == pytest.approx((0.08, 0.08, 0.09), abs=1e-6)  # scaled from millimetres
    pieces = _pieces(cup)
    assert 2 <= len(pieces) <= 12
    assert all(p.affordance is Affordance.WRAP_GRASP for p in cup.parts)
    (visual,) = [p for p in cup.parts if p.visible]
    assert len(visual.mesh.faces) == 2 * 72  # open: a back side too, so its inside is drawn
    # One convex hull would fill the cup; the pieces hold its walls and bottom only.
    hull_volume = ConvexHull(np.vstack([p.mesh.vertices + p.pos_m for p in pieces])).volume  # each at its centre
    assert sum(p.volume_m3 for p in pieces) < 0.6 * hull_volume
    inside = np.array([0.0, 0.0, 0.0])  # the middle of the cup, 4.5 cm above its bottom
    for p in pieces:
        eq = ConvexHull(p.mesh.vertices + p.pos_m).equations
        assert (eq[:, :3] @ inside + eq[:, 3]).max() > 0, f"{p.name} fills the inside of the cup"
    assert _compiled(cup).body("object").mass[0] == pytest.approx(0.12, rel=1e-4)


def test_decomposition_is_cached(tmp_path):
    path = write_obj(tmp_path / "cup.obj", *open_cup_mesh())
    first = mesh_object(path, size_m=0.09, max_pieces=4)
    assert list((tmp_path / "cache" / "mesh-pieces").glob("*.npz"))
    again = mesh_object(path, size_m=0.09, max_pieces=4)
    assert [p.mesh.vertices.tolist() for p in _pieces(again)] == [p.mesh.vertices.tolist() for p in _pieces(first)]


def _settle(world: SimWorld, seconds: float = 1.0) -> np.ndarray:
    start = world.data.xpos[world.object_body].copy()
    q_home = world.data.qpos[world.arm_qpos].copy()
    for _ in range(int(seconds / world.dt)):
        world.apply_joint_servo(q_home)
        world.step()  # raises SimulationError on NaN or exploding velocities
    assert np.all(np.isfinite(world.data.qpos))
    assert np.abs(world.data.qvel).max() < 1.0
    assert max((-world.data.contact[i].dist for i in range(world.data.ncon)), default=0.0) < 0.01
    return world.data.xpos[world.object_body] - start


@pytest.mark.sim
def test_registered_mesh_cup_rests_in_the_givers_hand(cup):
    OBJECTS.add("test-mesh-cup", cup)
    world = SimWorld(build_scene(compose("pinch-banana", object="test-mesh-cup")), seed=0)
    moved = _settle(world)
    assert np.linalg.norm(moved) < 0.01, f"the cup slipped {moved}"
    assert world.data.xpos[world.object_body][2] > TABLE_TOP_M + 0.1
    frame, seg = world.render("front", segmentation=True)
    visual = world.model.geom("object/visual").id
    assert (seg == visual).sum() > 50, "the cup's mesh is not seen"
    assert not np.isin(seg, [world.model.geom(f"object/{p.name}").id for p in _pieces(cup)]).any()
    world.close()


@pytest.mark.sim
def test_registered_mesh_box_rests_on_the_table(tmp_path):
    OBJECTS.add("test-mesh-box", mesh_object(write_obj(tmp_path / "b.obj", *box_mesh(0.04, 0.06, 0.09)), mass_kg=0.1))
    world = SimWorld(build_scene(compose("robot-to-human-hammer", object="test-mesh-box")), seed=0)
    moved = _settle(world)
    assert np.linalg.norm(moved) < 0.005
    z = world.data.xpos[world.object_body][2]
    assert z == pytest.approx(TABLE_TOP_M + 0.045, abs=0.003)  # on the table, not in it
    world.close()


@pytest.mark.parametrize("name, content, kwargs, match", [
    ("missing.obj", None, {}, "not found"),
    ("mesh.off", "OFF\n", {}, r"unsupported extension '\.off'; accepted: \.obj, \.stl, \.ply"),
    ("broken.ply", "ply\n", {}, "cannot be read as .ply"),
    ("empty.obj", "# nothing here\n", {}, "holds no triangles"),
    ("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n", {}, "holds no triangles"),
    ("nan.obj", "v 0 0 0\nv .1 0 0\nv 0 .1 0\nv nan 0 .1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n", {}, "not finite"),
    ("flat.obj", "v 0 0 0\nv .1 0 0\nv 0 .1 0\nv .1 .1 0\nf 1 2 3\nf 2 4 3\n", {}, "degenerate"),
    ("zero-area.obj", "v 0 0 0\nv .1 0 0\nv 0 .1 0\nv 0 0 .1\nf 1 1 2\nf 3 3 3\n", {}, "degenerate"),
    ("box.obj", "BOX", {"size_m": 0.0}, "size_m must be a positive length"),
    ("box.obj", "BOX", {"size_m": -0.1}, "size_m must be a positive length"),
    ("box.obj", "BOX", {"size_m": math.nan}, "size_m must be a positive length"),
    ("box.obj", "BOX", {"mass_kg": 0.0}, "mass_kg must be positive"),
    ("box.obj", "BOX", {"decomposition": "coacd"}, "accepted: vhacd, hull"),
    ("big.obj", "MM", {}, "pass size_m="),
])
def test_bad_input_is_one_clear_error_naming_the_file(tmp_path, name, content, kwargs, match):
    path = tmp_path / name
    if content == "BOX":
        write_obj(path, *box_mesh(0.05, 0.05, 0.05))
    elif content == "MM":
        write_obj(path, *box_mesh(50.0, 50.0, 80.0))  # millimetres, no size_m
    elif content is not None:
        path.write_text(content)
    with pytest.raises(ConfigError, match=match) as info:
        mesh_object(path, **kwargs)
    assert name in str(info.value)
    assert "\n" not in str(info.value)


def test_mesh_parts_are_validated():
    v, f = box_mesh(0.01, 0.01, 0.01)
    mesh = MeshGeometry(np.array(v), np.array(f, dtype=np.int32))
    with pytest.raises(ConfigError, match="mesh part needs"):
        ObjectPart(name="m", geom_type="mesh")
    with pytest.raises(ConfigError, match="neither collides nor is visible"):
        ObjectPart(name="m", geom_type="mesh", mesh=mesh, collides=False, visible=False)
    with pytest.raises(ConfigError, match="at least one part that collides"):
        ObjectModel(name="ghost", category="x", source="x", mass_kg=0.1, rgba=(1, 1, 1, 1),
                    parts=(ObjectPart(name="m", geom_type="mesh", mesh=mesh, collides=False),))
    with pytest.raises(ConfigError, match="triangles indexing"):
        MeshGeometry(np.array(v), np.array([[0, 1, 99]]))


# ---- up axis, rotation, scale, density, grip point, per-part affordances (issue 32, item 2) ----

def open_tube_y_up(path: Path, radius=0.03, height=0.1) -> Path:
    """A cylinder without its caps (not watertight), its axis along y as a +y-up data set has it."""
    import trimesh

    tube = trimesh.creation.cylinder(radius=radius, height=height, sections=24)
    tube.update_faces(np.abs(tube.face_normals[:, 2]) < 0.5)
    tube.remove_unreferenced_vertices()
    tube.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    tube.export(path)
    return path


def test_up_axis_stands_a_y_up_mesh_upright_and_density_uses_the_hull(tmp_path):
    from handoverkit.sim.mesh_objects import load_mesh_object

    path = open_tube_y_up(tmp_path / "tube.obj")
    assert mesh_object(path, decomposition="hull").size_m == pytest.approx((0.06, 0.1, 0.06), abs=1e-3)
    loaded = load_mesh_object(path, up_axis="+y", density_kg_m3=1000.0, decomposition="hull")
    assert loaded.model.size_m == pytest.approx((0.06, 0.06, 0.1), abs=1e-3)  # its axis now along z
    assert not loaded.watertight and any("convex hull" in n and "tube.obj" in n for n in loaded.notes)
    hull = math.pi * 0.03**2 * 0.1  # the hull of 24 sections is a little less than the cylinder
    assert loaded.model.mass_kg == pytest.approx(1000.0 * hull, rel=0.03)
    turned = mesh_object(path, up_axis="+y", rotation_deg=(0, 90, 0), scale=2.0, decomposition="hull")
    assert turned.size_m == pytest.approx((0.2, 0.12, 0.12), abs=2e-3)  # turned onto x, twice as long
    gripped = mesh_object(path, up_axis="+y", grip_point_m=(0.0, 0.0, 0.03), decomposition="hull")
    assert gripped.grip_point_m == (0.0, 0.0, 0.03)


def _two_part_hammer(tmp_path: Path) -> list[tuple[Path, str]]:
    handle = write_obj(tmp_path / "handle.obj", *box_mesh(0.20, 0.025, 0.02, offset=(-0.10, -0.0125, -0.01)))
    head = write_obj(tmp_path / "head.obj", *box_mesh(0.03, 0.08, 0.028, offset=(0.10, -0.04, -0.014)))
    return [(handle, "grasp"), (head, "pound")]


def test_labelled_obj_groups_and_part_files_give_the_same_parts(tmp_path):
    parts = _two_part_hammer(tmp_path)
    from_files = mesh_object(parts=parts, name="two-part", category="hammer", decomposition="hull")
    labels = {p.name: p.affordance for p in from_files.parts}
    assert labels == {"handle-visual": Affordance.GRASP, "handle-piece-0": Affordance.GRASP,
                      "head-visual": Affordance.POUND, "head-piece-0": Affordance.POUND}
    # one OBJ whose groups are named after affordances
    text = ""
    n = 0
    for (file, aff) in parts:
        body = file.read_text().splitlines()[1:]
        vs = [line for line in body if line.startswith("v ")]
        fs = [line for line in body if line.startswith("f ")]
        text += "\n".join(vs) + f"\ng {aff}\n" + "\n".join(
            "f " + " ".join(str(int(i) + n) for i in line.split()[1:]) for line in fs) + "\n"
        n += len(vs)
    (tmp_path / "hammer.obj").write_text(text)
    labelled = mesh_object(tmp_path / "hammer.obj", category="hammer", decomposition="hull")
    assert {p.name: p.affordance for p in labelled.parts} == {
        "grasp-visual": Affordance.GRASP, "grasp-piece-0": Affordance.GRASP,
        "pound-visual": Affordance.POUND, "pound-piece-0": Affordance.POUND}
    assert labelled.size_m == pytest.approx(from_files.size_m)
    (tmp_path / "mixed.obj").write_text(text.replace("g pound", "g Head_01"))
    with pytest.raises(ConfigError, match="'head_01' beside affordance labels"):
        mesh_object(tmp_path / "mixed.obj")


def _labelled_ply(path, parts, label_property="label"):
    """An ASCII PLY of the part files' triangles, each face labelled with its part's UMD id."""
    from handoverkit.core.affordance import affordance_id

    vertices, faces = [], []
    for file, aff in parts:
        body = file.read_text().splitlines()
        vs = [[float(x) for x in line.split()[1:4]] for line in body if line.startswith("v ")]
        fs = [[int(i) - 1 + len(vertices) for i in line.split()[1:]] for line in body if line.startswith("f ")]
        vertices += vs
        faces += [(f, affordance_id(aff)) for f in fs]
    head = ["ply", "format ascii 1.0", f"element vertex {len(vertices)}", "property float x", "property float y",
            "property float z", f"element face {len(faces)}", "property list uchar int vertex_indices",
            f"property uchar {label_property}", "end_header"]
    rows = [" ".join(map(str, v)) for v in vertices] + [f"{len(f)} {' '.join(map(str, f))} {k}" for f, k in faces]
    path.write_text("\n".join(head + rows) + "\n")
    return path


def test_a_ply_with_face_labels_gives_the_same_parts_as_the_part_files(tmp_path):
    parts = _two_part_hammer(tmp_path)
    from_files = mesh_object(parts=parts, name="two-part", category="hammer", decomposition="hull")
    labelled = mesh_object(_labelled_ply(tmp_path / "hammer.ply", parts), category="hammer", decomposition="hull")
    assert {p.affordance for p in labelled.parts} == {Affordance.GRASP, Affordance.POUND}
    assert labelled.size_m == pytest.approx(from_files.size_m)
    plain = mesh_object(_labelled_ply(tmp_path / "plain.ply", parts, label_property="quality"), decomposition="hull")
    assert {p.affordance for p in plain.parts} == {Affordance.GRASP}  # no label property: one part, --affordance
    bad = tmp_path / "bad.ply"
    bad.write_text((tmp_path / "hammer.ply").read_text().replace(" 5\n", " 9\n"))
    with pytest.raises(ConfigError, match=r"values \[9\] are not affordances; accepted: 1 grasp"):
        mesh_object(bad)


@pytest.mark.sim
def test_two_part_mesh_hammer_is_judged_by_its_parts_in_a_robot_to_human_scene(tmp_path):
    from handoverkit.bench.judges.robot_to_human import orientation_check
    obj = mesh_object(parts=_two_part_hammer(tmp_path), name="test-mesh-hammer", category="hammer", mass_kg=0.4)
    OBJECTS.add(obj.name, obj)
    world = SimWorld(build_scene(compose("robot-to-human-hammer", object=obj.name)), seed=0)
    truth = world.scene.obj  # what the judge and the receiver read
    assert {p.affordance for p in truth.parts if p.collides} == {Affordance.GRASP, Affordance.POUND}
    assert all(p.pos_m[0] < 0.0 for p in truth.parts if p.collides and p.affordance is Affordance.GRASP)
    assert all(p.pos_m[0] > 0.05 for p in truth.parts if p.collides and p.affordance is Affordance.POUND)
    # handle towards the receiver (at -x of the object): the handle rule holds; turned round it fails
    towards = orientation_check(truth, np.eye(3), np.zeros(3), np.array([-1.0, 0.0]))
    away = orientation_check(truth, np.diag([-1.0, -1.0, 1.0]), np.zeros(3), np.array([-1.0, 0.0]))
    assert towards["rule"] == "handle-to-receiver" and towards["correct"] and towards["handle_deg"] < 5
    assert not away["correct"]
    moved = _settle(world, 0.5)
    assert np.linalg.norm(moved) < 0.01  # it lies still on the table
    world.close()


@pytest.mark.sim
def test_grip_point_puts_that_point_in_the_givers_fingers(tmp_path):
    from handoverkit.sim.giver import place_giver

    path = open_tube_y_up(tmp_path / "tube.obj")
    plain = mesh_object(path, up_axis="+y", decomposition="hull")
    held = mesh_object(path, up_axis="+y", decomposition="hull", grip_point_m=(0.0, 0.0, 0.02))
    config = compose("pinch-banana").giver
    a, b = place_giver(config, plain.bounds_m), place_giver(config, held.bounds_m, held.grip_point_m)
    assert not np.allclose(a.root_position_m, b.root_position_m)  # the hand moves to hold it there
    OBJECTS.add("test-gripped-tube", held)
    world = SimWorld(build_scene(compose("pinch-banana", object="test-gripped-tube")), seed=0)
    assert np.linalg.norm(_settle(world, 0.5)) < 0.01
    world.close()


@pytest.mark.parametrize("kwargs, match", [
    ({"up_axis": "y"}, r"up axis 'y'; accepted: \+z, -z, \+y, -y, \+x, -x"),
    ({"size_m": 0.1, "scale": 2.0}, "not both"),
    ({"mass_kg": 0.1, "density_kg_m3": 500.0}, "not both"),
    ({"density_kg_m3": -1.0}, "density_kg_m3 must be positive"),
    ({"scale": 0.0}, "scale must be a positive factor"),
    ({"rotation_deg": (0, 90)}, "rotation_deg must be 3"),
    ({"grip_point_m": (0, math.nan, 0)}, "grip_point_m must be 3 finite"),
    ({"affordance": "hold"}, "affordance 'hold'; accepted: grasp"),
    ({"scale": 1000.0}, r"at scale 1000.*pass size_m= .* or scale="),
])
def test_new_settings_are_checked_naming_the_file(tmp_path, kwargs, match):
    path = write_obj(tmp_path / "cube.obj", *box_mesh(0.05, 0.05, 0.05))
    with pytest.raises(ConfigError, match=match) as info:
        mesh_object(path, decomposition="hull", **kwargs)
    assert "cube.obj" in str(info.value) and "\n" not in str(info.value)


_MJCF_HAMMER = """<mujoco model="hammer">
  <worldbody>
    <body name="hammer" pos="0.3 0 0.2" euler="0 0 30">
      <freejoint/>
      <geom name="handle_grasp" type="capsule" size="0.012 0.1" pos="-0.1 0 0" euler="0 90 0"/>
      <geom name="head_pound" type="box" size="0.015 0.04 0.014" pos="0.01 0 0"/>
      <body name="tag" pos="-0.2 0 0"><geom type="sphere" size="0.01"/></body>
    </body>
  </worldbody>
</mujoco>
"""
_URDF_BOX = """<robot name="crate"><link name="crate">
  <inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
  <collision><geometry><box size="0.06 0.04 0.1"/></geometry></collision>
</link></robot>
"""


@pytest.mark.sim
def test_an_mjcf_object_is_its_first_bodys_geoms_in_its_frame_with_affordances_by_geom_name(tmp_path):
    from handoverkit.sim.mesh_objects import load_mesh_object

    path = tmp_path / "hammer.xml"
    path.write_text(_MJCF_HAMMER)
    loaded = load_mesh_object(path, name="mjcf-hammer", category="hammer", mass_kg=0.45, decomposition="hull")
    by_affordance = {p.affordance.value for p in loaded.model.parts if p.collides}
    assert by_affordance == {"grasp", "pound"} and loaded.watertight
    # in the body's own frame (its pose in the file does not matter): from the handle's far cap (-0.212 m) to the
    # head's face (+0.025 m); the child body's sphere lies within
    lo, hi = _bounds(loaded.model)
    assert hi[0] - lo[0] == pytest.approx(0.237, abs=2e-3)
    assert len([p for p in loaded.model.parts if p.collides]) == 3
    assert hi[1] - lo[1] == pytest.approx(0.08, abs=1e-3) and hi[2] - lo[2] == pytest.approx(0.028, abs=1e-3)


@pytest.mark.sim
def test_a_urdf_link_is_an_object_and_a_bad_description_is_one_line(tmp_path):
    from handoverkit.sim.mesh_objects import load_mesh_object

    path = tmp_path / "crate.urdf"
    path.write_text(_URDF_BOX)
    lo, hi = _bounds(load_mesh_object(path, mass_kg=0.2, decomposition="hull").model)
    np.testing.assert_allclose(hi - lo, [0.06, 0.04, 0.1], atol=1e-6)
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><geom type='nonsense'/></body></worldbody></mujoco>")
    with pytest.raises(ConfigError, match="bad.xml' cannot be read by MuJoCo"):
        load_mesh_object(bad)


def _bounds(model) -> tuple[np.ndarray, np.ndarray]:
    """The object's bounding box over its collision pieces, in the object frame."""
    from handoverkit.core.geometry import quat_to_matrix

    pts = np.vstack([p.mesh.vertices @ quat_to_matrix(np.asarray(p.quat_wxyz)).T + np.asarray(p.pos_m)
                     for p in model.parts if p.collides and p.mesh is not None])
    return pts.min(axis=0), pts.max(axis=0)


# ---- a scan's small holes and flipped triangles (a public data set's banana: +y up, a hole) ----

def bent_tube_y_up(path: Path, hole: bool = True, n_u: int = 24, n_v: int = 16) -> Path:
    """A closed tube bent like a banana (19 cm long, 3.2 cm thick), its ends curving up toward +y
    as a +y-up data set has it; with `hole`, the two triangles on top of its middle missing."""
    arc_r, tube_r, angle = 0.1, 0.016, np.radians(110)
    vs = np.linspace(0, 2 * np.pi, n_v, endpoint=False)
    rings = [np.array([arc_r * np.sin(u), arc_r * (1 - np.cos(u)), 0.0])
             + tube_r * (np.cos(vs)[:, None] * [-np.sin(u), np.cos(u), 0.0] + np.sin(vs)[:, None] * [0.0, 0.0, 1.0])
             for u in np.linspace(-angle / 2, angle / 2, n_u)]
    v = np.vstack([*rings, rings[0].mean(axis=0), rings[-1].mean(axis=0)])
    f = []
    for i in range(n_u - 1):
        for j in range(n_v):
            a, b, c, d = i * n_v + j, i * n_v + (j + 1) % n_v, (i + 1) * n_v + j, (i + 1) * n_v + (j + 1) % n_v
            f += [[a, b, c], [b, d, c]]
    first, last = n_u * n_v, n_u * n_v + 1  # the end caps
    f += [[first, (j + 1) % n_v, j] for j in range(n_v)]
    f += [[last, (n_u - 1) * n_v + j, (n_u - 1) * n_v + (j + 1) % n_v] for j in range(n_v)]
    if hole:
        top = 2 * (n_u // 2) * n_v  # v = 0 faces the arc's centre: the top of the middle
        del f[top:top + 2]
    return write_obj(path, v, f)


def test_a_small_hole_is_closed_for_the_pieces_and_the_volume(tmp_path):
    from handoverkit.sim.mesh_objects import load_mesh_object

    whole = load_mesh_object(bent_tube_y_up(tmp_path / "whole.obj", hole=False), up_axis="+y", density_kg_m3=1000.0,
                             cache=False)
    bitten = load_mesh_object(bent_tube_y_up(tmp_path / "bitten.obj"), up_axis="+y", density_kg_m3=1000.0, cache=False)
    assert whole.watertight and not bitten.watertight
    assert bitten.model.size_m == pytest.approx((0.19, 0.032, 0.068), abs=1e-3)  # upright: its ends up
    # the mass from the density and the tube's own volume, not its convex hull's (1.8 times as much)
    assert bitten.volume_m3 == pytest.approx(whole.volume_m3, rel=0.01)
    assert bitten.model.mass_kg == pytest.approx(1000.0 * whole.volume_m3, rel=0.01)
    hull = ConvexHull(np.vstack([p.mesh.vertices for p in bitten.model.parts if p.visible])).volume
    assert hull > 1.5 * whole.volume_m3
    assert [n for n in bitten.notes if n.startswith("bitten.obj is not watertight: 1 small hole")]
    # V-HACD fills the inside of a closed mesh; of an open one it makes a shell, thinner pieces
    pieces = sum(p.volume_m3 for p in _pieces(bitten.model))
    assert 0.9 * whole.volume_m3 < pieces < 1.3 * whole.volume_m3
    (visual,) = [p for p in bitten.model.parts if p.visible]
    assert len(visual.mesh.faces) == 2 * (2 * 23 * 16 + 2 * 16 - 2)  # the file's triangles, drawn from both sides


def test_an_opening_stays_open(tmp_path):
    """A tube's open ends are no holes to close: it stays a tube, its volume its convex hull's."""
    from handoverkit.sim.mesh_objects import load_mesh_object

    loaded = load_mesh_object(open_tube_y_up(tmp_path / "tube.obj"), up_axis="+y", density_kg_m3=1000.0, max_pieces=8)
    assert not loaded.watertight and not [n for n in loaded.notes if "small hole" in n]
    inside = np.zeros(3)  # the middle of the tube
    for p in _pieces(loaded.model):
        eq = ConvexHull(p.mesh.vertices + p.pos_m).equations
        assert (eq[:, :3] @ inside + eq[:, 3]).max() > 0, f"{p.name} fills the tube"


def test_triangles_wound_against_their_neighbours_are_turned(tmp_path):
    """A scan with some triangles flipped: the volume (the mass from the density) and the drawn
    surface are those of the solid."""
    import trimesh

    from handoverkit.sim.mesh_objects import load_mesh_object

    v, f = box_mesh(0.05, 0.05, 0.1)
    flipped = [t[::-1] if i in (0, 5, 7) else t for i, t in enumerate(f)]
    loaded = load_mesh_object(write_obj(tmp_path / "flipped.obj", v, flipped), density_kg_m3=1000.0,
                              decomposition="hull")
    assert loaded.watertight and loaded.model.mass_kg == pytest.approx(0.25, rel=1e-6)
    (visual,) = [p for p in loaded.model.parts if p.visible]
    drawn = trimesh.Trimesh(visual.mesh.vertices, visual.mesh.faces, process=False)
    assert drawn.is_winding_consistent and drawn.volume == pytest.approx(2.5e-4, rel=1e-6)  # outward
