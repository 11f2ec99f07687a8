"""The HANet data set's sites (three federated clients and four test sets, the seed 001's Sec.
III-C and Table II) and how each draws its scenes and views.

Sites differ as the seed's subsets do (non-IID): object subsets, surfaces and lighting, the
giver's pose (standing at a table, or lying in a bed: hand offered low, turned, from the bed's
side), camera ranges and angles, the share of left hands, and the multi-view re-projection.
The giver model is one right hand; a left hand is its mirror image (image flipped, theta to
-theta), which is exact for the pixels and the labels alike.
"""
from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

# Objects (handoverkit.sim.objects): ten held out of every training site for the test sets, as
# the seed's HA-Rotated holds out its ten; each is under 6 cm along one side, as the seed's are.
HELD_OUT = ("golf-ball", "lime", "pink-lego", "spoon", "scissors", "smarties", "box", "clamps", "knife",
            "plastic-chain")
UPRIGHT = ("golf-ball", "lime", "box", "smarties", "pink-lego")  # five, as the seed's HA-Upright
OFFICE = ("banana", "yellow-lego", "blue-lego", "tennis-ball", "soft-dice", "marker", "foam-brick", "mug", "hammer",
          "spatula", "side-box-long", "green-cup")
MEDBED = ("bottle", "green-cup", "orange", "banana", "badge-holder", "scoop", "marker", "soft-dice", "foam-brick",
          "tennis-ball", "mug", "blue-lego")
MULTIVIEW = ("ladle", "mallet", "hammer", "tennis-ball", "blue-lego", "foam-brick", "side-box-flat", "mug", "orange",
             "yellow-lego", "bowl", "spatula")


@dataclass(frozen=True, kw_only=True)
class SiteSpec:
    name: str
    kind: str  # "handover", "multiview" (two cameras re-projected) or "table" (objects on a table, no hand)
    description: str
    objects: tuple[str, ...]
    style: str  # surfaces, see hanet_render.STYLES
    holds: tuple[tuple[str, float], ...] = (("pinch", 0.4), ("multi-finger", 0.45), ("open-palm", 0.15))
    lateral_prob: float = 0.25
    offer_z_m: tuple[float, float] = (0.95, 1.3)
    hand_roll_deg: tuple[float, float] = (-35.0, 35.0)
    hand_pitch_deg: tuple[float, float] = (-25.0, 25.0)
    azimuth_deg: tuple[float, float] = (-60.0, 60.0)  # of the camera about the object, 0 = toward the robot
    elevation_deg: tuple[float, float] = (-10.0, 40.0)
    range_m: tuple[float, float] = (0.25, 0.6)  # camera to the object's centre
    ranges_m: tuple[float, ...] = ()  # discrete ranges (+-1 cm) cycled over the images instead
    camera_rolls_deg: tuple[float, ...] = (0.0,)  # cycled over the images
    roll_jitter_deg: float = 8.0
    occlusion_bins: bool = False  # alternate views with > 40 % and < 40 % of the object hidden by the hand
    left_hand_prob: float = 0.5
    light_range: tuple[float, float] = (0.5, 1.0)
    camera_model: str = "realsense-d435"
    views_per_scene: int = 6
    objects_per_scene: tuple[int, int] = (1, 1)
    cluster_radius_m: float = 0.0  # table scenes: objects within this of a centre (0: anywhere on the table)
    bed: bool = False  # the table becomes a bed (1 x 2 m) under the giver's hand and forearm


SITES: dict[str, SiteSpec] = {s.name: s for s in (
    SiteSpec(name="office", kind="handover", style="office", objects=OFFICE,
             description="HA-Office-like: a giver standing at the table, office surfaces and bright light"),
    SiteSpec(name="medbed", kind="handover", style="bed", objects=MEDBED, lateral_prob=0.5, offer_z_m=(0.82, 0.95),
             hand_roll_deg=(-60.0, 60.0), hand_pitch_deg=(-45.0, 10.0), azimuth_deg=(-75.0, 75.0),
             elevation_deg=(35.0, 75.0), range_m=(0.25, 0.55), light_range=(0.3, 0.7), left_hand_prob=0.6, bed=True,
             holds=(("pinch", 0.35), ("multi-finger", 0.4), ("open-palm", 0.25)),
             description="HA-MedBed-like: a giver lying in bed (hand low over the sheets, turned, offered from "
                         "the bedside), cameras from above, pale bed linen, dim light"),
    SiteSpec(name="multiview", kind="multiview", style="lab", objects=MULTIVIEW, lateral_prob=0.0,
             offer_z_m=(0.95, 1.25), holds=(("pinch", 0.5), ("multi-finger", 0.5)), range_m=(0.3, 0.6),
             elevation_deg=(5.0, 55.0), views_per_scene=4, light_range=(0.4, 0.9),
             description="HA-MultiView-like: two scene cameras 90 deg apart, fused and re-projected into a "
                         "virtual camera between them; null pixels black"),
    SiteSpec(name="test-upright", kind="handover", style="office", objects=UPRIGHT, lateral_prob=0.0,
             holds=(("pinch", 0.5), ("multi-finger", 0.5)), offer_z_m=(1.0, 1.2), hand_roll_deg=(-5.0, 5.0),
             hand_pitch_deg=(-5.0, 5.0), azimuth_deg=(-30.0, 30.0), elevation_deg=(-5.0, 20.0),
             range_m=(0.1, 0.4), roll_jitter_deg=0.0, views_per_scene=4,
             description="HA-Upright-like: five held-out objects in an upright hand, camera level, 10-40 cm"),
    SiteSpec(name="test-rotated", kind="handover", style="bed", objects=HELD_OUT, lateral_prob=0.5,
             offer_z_m=(0.82, 0.95), hand_roll_deg=(-60.0, 60.0), hand_pitch_deg=(-45.0, 10.0),
             holds=(("pinch", 0.4), ("multi-finger", 0.6)), azimuth_deg=(-75.0, 75.0), elevation_deg=(20.0, 70.0),
             ranges_m=(0.1, 0.2, 0.3, 0.4), camera_rolls_deg=(0.0, 45.0, 90.0, -45.0), roll_jitter_deg=0.0,
             occlusion_bins=True, light_range=(0.3, 0.7), views_per_scene=4, bed=True,
             description="HA-Rotated-like: ten held-out objects, giver lying in bed, camera rolls 0/45/90/-45 deg, "
                         "occlusion > / < 40 %, ranges 10/20/30/40 cm"),
    SiteSpec(name="test-table", kind="table", style="table", objects=HELD_OUT + OFFICE + MEDBED + MULTIVIEW,
             objects_per_scene=(1, 4), azimuth_deg=(-90.0, 90.0), elevation_deg=(35.0, 75.0), range_m=(0.45, 0.8),
             left_hand_prob=0.0, views_per_scene=4,
             description="YCB-Obj-like: one to four objects lying on a table as they rest, no hand"),
    SiteSpec(name="test-clutter", kind="table", style="bin", objects=HELD_OUT, objects_per_scene=(2, 5),
             cluster_radius_m=0.12, azimuth_deg=(-180.0, 180.0), elevation_deg=(65.0, 89.0), range_m=(0.45, 0.75),
             left_hand_prob=0.0, views_per_scene=4,
             description="ARC-Cluttered-like: two to five held-out objects (3.5 on average) in a tight cluster, "
                         "seen from above, no hand"),
)}


def _u(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(*lo_hi))


def _giver(spec: SiteSpec, rng: np.random.Generator):
    from handoverkit.sim.config import GiverConfig, HoldType, Presentation

    names, weights = zip(*spec.holds)
    hold = HoldType(names[rng.choice(len(names), p=np.array(weights) / sum(weights))])
    if rng.uniform() < spec.lateral_prob:
        pres, xy = Presentation.LATERAL, (rng.uniform(0.35, 0.55), rng.uniform(0.15, 0.35))
    else:
        pres, xy = Presentation.FRONTAL, (rng.uniform(0.42, 0.68), rng.uniform(-0.2, 0.2))
    return GiverConfig(hold=hold, presentation=pres, object_position_m=(float(xy[0]), float(xy[1]), _u(rng, spec.offer_z_m)),
                       roll_deg=_u(rng, spec.hand_roll_deg), pitch_deg=_u(rng, spec.hand_pitch_deg))


@dataclass(kw_only=True)
class _Scene:
    model: mujoco.MjModel
    data: mujoco.MjData
    targets: list[tuple[set[int], Any, Any, str]]  # (object geoms, cloud, obstacles, object name)
    centre_m: NDArray
    blockers: Any  # Obstacles the camera must not sit in
    giver_geoms: list[int]
    palm_m: NDArray | None
    dark: list[int]
    close: Any


def handover_scene(spec: SiteSpec, rng: np.random.Generator, render_width_px: int) -> _Scene | None:
    """A settled scene of the giver holding one of the site's objects (None: the draw cannot be built)."""
    from handoverkit.core.errors import HandoverkitError
    from handoverkit.learning.hanet_labels import obstacles_from, surface_points
    from handoverkit.learning.hanet_render import CAMERA_NAME
    from handoverkit.sim.config import CameraMount, SceneConfig
    from handoverkit.sim.objects import OBJECTS
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.world import SimWorld

    name = spec.objects[rng.integers(len(spec.objects))]
    cam = CameraMount(name=CAMERA_NAME.removeprefix("cam_"), model=spec.camera_model, width_px=max(64, render_width_px))
    try:
        scene = build_scene(SceneConfig(arm="panda", effector="parallel-jaw", object=name, giver=_giver(spec, rng),
                                        cameras=(cam,)))
        world = SimWorld(scene, seed=int(rng.integers(2**31)))
    except HandoverkitError:  # an impossible pose (object inside the hand): draw again
        return None
    m, d = world.model, world.data
    m.geom_rgba[sorted(world.robot_geoms), 3] = 0.0  # the robot is not in the seed's pictures (nor in the way)
    table = m.geom("table").id
    if spec.bed:  # rendered and checked only, never simulated: the hand has settled already
        p = np.asarray(scene.placement.object_position_m if scene.placement is not None else (0.55, 0.0, 1.0))
        m.geom_pos[table][:2] = p[:2] + np.array([0.25, 0.0])
        m.geom_size[table][:2] = (0.5, 1.0)
        mujoco.mj_forward(m, d)
    giver = [g for g in sorted(world.giver_geoms) if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH]
    obj = set(world.object_geoms)
    cloud = surface_points(m, d, obj)
    obstacles = obstacles_from(m, d, [(giver, 0.01)], table_geom=table)
    blockers = obstacles_from(m, d, [(giver, 0.0), (sorted(obj), 0.0)], table_geom=table)
    return _Scene(model=m, data=d, targets=[(obj, cloud, obstacles, name)], centre_m=cloud.points_m.mean(0).astype(float),
                  blockers=blockers, giver_geoms=sorted(world.giver_geoms),
                  palm_m=np.array(world.ground_truth().palm_pose.position_m), close=world.close,
                  dark=sorted(obj) if OBJECTS.get(name).dark_or_shiny else [])


def table_scene(spec: SiteSpec, rng: np.random.Generator) -> _Scene | None:
    """Objects resting on the table as modelled, at random yaw and without overlap; no giver."""
    from handoverkit.core.geometry import axis_angle_to_quat
    from handoverkit.learning.hanet_labels import obstacles_from, surface_points
    from handoverkit.learning.hanet_render import CAMERA_NAME
    from handoverkit.sim.objects import OBJECTS, add_object_body
    from handoverkit.sim.scene import TABLE_TOP_M

    spec_ = mujoco.MjSpec()
    spec_.compiler.degree = False
    spec_.visual.global_.offwidth, spec_.visual.global_.offheight = 1920, 1440
    for tex in ("sky", "floor", "table"):
        kind = mujoco.mjtTexture.mjTEXTURE_SKYBOX if tex == "sky" else mujoco.mjtTexture.mjTEXTURE_2D
        spec_.add_texture(name=tex, type=kind, builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT, rgb1=[0.5] * 3, rgb2=[0.5] * 3,
                          width=128, height=128)
    spec_.add_material(name="floor", textures=["", "floor"] + [""] * 8, texrepeat=[8, 8])
    spec_.add_material(name="table", textures=["", "table"] + [""] * 8, texrepeat=[2, 2])
    wb = spec_.worldbody
    wb.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[4, 4, 0.05], material="floor")
    wb.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.3, 0.45, TABLE_TOP_M / 2],
                pos=[0.1, 0, TABLE_TOP_M / 2], material="table")
    wb.add_light(name="key", pos=[0.3, -0.6, 2.6], dir=[0, 0.25, -1], diffuse=[0.7] * 3, castshadow=False)
    wb.add_light(name="fill", pos=[-0.6, 0.8, 2.2], dir=[0.3, -0.3, -1], diffuse=[0.35] * 3, castshadow=False)
    wb.add_camera(name=CAMERA_NAME, pos=[0, 0, 2], fovy=45)
    lo, hi = spec.objects_per_scene
    names = [spec.objects[i] for i in rng.choice(len(spec.objects), size=int(rng.integers(lo, hi + 1)), replace=False)]
    centre = np.array([rng.uniform(-0.02, 0.22), rng.uniform(-0.2, 0.2)])
    placed: list[tuple[NDArray, float]] = []
    for k, name in enumerate(names):
        obj = OBJECTS.get(name)
        r = 0.5 * float(np.hypot(obj.size_m[0], obj.size_m[1]))
        for _ in range(60):
            if spec.cluster_radius_m > 0:
                xy = centre + rng.uniform(-1, 1, 2) * spec.cluster_radius_m
            else:
                xy = np.array([rng.uniform(-0.17 + r, 0.37 - r), rng.uniform(-0.42 + r, 0.42 - r)])
            if all(np.linalg.norm(xy - p) >= 0.9 * (r + q) for p, q in placed):
                break
        else:
            continue
        placed.append((xy, r))
        yaw = rng.uniform(-np.pi, np.pi)
        add_object_body(wb, obj, name=f"object{k}", pos_m=(float(xy[0]), float(xy[1]), TABLE_TOP_M + obj.bottom_offset_m + 1e-3),
                        quat_wxyz=tuple(axis_angle_to_quat([0.0, 0.0, 1.0], yaw)))
    model = spec_.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    bodies = {model.body(f"object{k}").id: names[k] for k in range(len(names)) if mujoco.mj_name2id(
        model, mujoco.mjtObj.mjOBJ_BODY, f"object{k}") >= 0}
    geoms = {b: {g for g in range(model.ngeom) if model.geom_bodyid[g] == b} for b in bodies}
    table = model.geom("table").id
    targets = []
    for b, name in bodies.items():
        others = sorted(g for c, gs in geoms.items() if c != b for g in gs)
        targets.append((geoms[b], surface_points(model, data, geoms[b]),
                        obstacles_from(model, data, [(others, 0.003)], table_geom=table, shallow_grasps=True), name))
    every = sorted(g for gs in geoms.values() for g in gs)
    dark = [g for b, n in bodies.items() if OBJECTS.get(n).dark_or_shiny for g in geoms[b]]
    centre3 = np.array([*np.mean([p for p, _ in placed], axis=0), TABLE_TOP_M + 0.03])
    return _Scene(model=model, data=data, targets=targets, centre_m=centre3,
                  blockers=obstacles_from(model, data, [(every, 0.0)], table_geom=table), giver_geoms=[], palm_m=None, dark=dark,
                  close=lambda: None)


def camera_ok(scene: _Scene, position_m: NDArray, margin_m: float = 0.02) -> bool:
    """The camera sits outside the hand, the objects and the table."""
    b = scene.blockers
    if len(b.radii_m) and (np.linalg.norm(b.centres_m - position_m, axis=1) - b.radii_m).min() < margin_m:
        return False
    x0, x1, y0, y1 = b.table_xy_m
    on_table = x0 - margin_m < position_m[0] < x1 + margin_m and y0 - margin_m < position_m[1] < y1 + margin_m
    return bool(position_m[2] > ((b.table_top_m or 0.0) + margin_m if on_table else 0.05))


def view_direction(spec: SiteSpec, scene: _Scene, rng: np.random.Generator, toward_hand: bool = False) -> NDArray:
    """A unit vector from the object to the camera: from the robot's side by the site's azimuth and
    elevation, or (for heavy occlusion) from the giver's hand's side."""
    c = scene.centre_m
    r0 = -np.array([c[0], c[1], 0.0])
    r0 = r0 / np.linalg.norm(r0) if np.linalg.norm(r0) > 1e-6 else np.array([-1.0, 0.0, 0.0])
    if toward_hand and scene.palm_m is not None:
        v = scene.palm_m - c
        v = v / np.linalg.norm(v) + rng.normal(0, 0.35, 3)
        return v / np.linalg.norm(v)
    az, el = np.radians(_u(rng, spec.azimuth_deg)), np.radians(_u(rng, spec.elevation_deg))
    side = np.array([-r0[1], r0[0], 0.0])
    return np.cos(el) * (np.cos(az) * r0 + np.sin(az) * side) + np.array([0.0, 0.0, np.sin(el)])


def iter_sites() -> Iterator[SiteSpec]:
    yield from SITES.values()


__all__ = ["HELD_OUT", "SITES", "SiteSpec", "UPRIGHT", "camera_ok", "handover_scene", "iter_sites", "table_scene",
           "view_direction"]
