"""The giver hand's skin: procedural meshes that make the Adroit kinematics look like a human
adult right hand to a camera (and to MediaPipe's palm detector, which is trained on photos of
real hands and does not fire on the robot hand's mechanical meshes).

Visual only: every geom here is contype 0, conaffinity 0, group 1. Each one rides on the body it
covers, so the skin follows the joints and the keypoint sites (kp00..kp20) stay on the visible
hand. Segments are sphere-swept cones whose end spheres sit on the joint axes with equal radii on
both sides of a joint, so a flexed joint stays closed (a knuckle, not a gap).

Frame conventions are the hand's (see giver_hand.py): fingers along +z, palm normal along -y,
thumb on +x.
"""
from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

SKIN_RGBA = (0.86, 0.64, 0.52, 1.0)
NAIL_RGBA = (0.93, 0.74, 0.68, 1.0)
# Finger thickness relative to the middle finger, and depth (palm to back) over width.
FINGER_SCALE = {"ff": 0.97, "mf": 1.0, "rf": 0.95, "lf": 0.85}
FINGER_DEPTH = 0.86
# Radii at the MCP, PIP, DIP joints and the fingertip's sphere, middle finger (m).
FINGER_RADII = (0.0112, 0.0102, 0.0092, 0.0082)
SEGMENT_LENGTHS = (0.045, 0.025)  # proximal, middle: the joint-to-joint distances of the kinematics
TIP_REACH = 0.0285  # distal joint to the skin's end, just past the keypoint at 0.026
THUMB_RADII = (0.0135, 0.0108, 0.0098, 0.0085)  # CMC, MCP, IP, tip
THUMB_LENGTHS = (0.038, 0.032)
THUMB_TIP_REACH = 0.0295  # keypoint at 0.0275


def tapered_capsule(r0: float, r1: float, length: float, *, depth: float = 1.0, n_around: int = 24,
                    n_cap: int = 7) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """Hull of a sphere of radius r0 at the origin and one of r1 at (0, 0, length), y scaled by
    depth: vertices and outward-facing triangles."""
    if length <= abs(r0 - r1):
        raise ValueError("one end sphere would swallow the other")
    alpha = np.arcsin((r0 - r1) / length)  # latitude where the cone touches both spheres
    lat0 = np.linspace(-np.pi / 2, alpha, n_cap + 1)[1:]
    lat1 = np.linspace(alpha, np.pi / 2, n_cap + 1)[:-1]
    rings = [(r0 * np.cos(a), r0 * np.sin(a)) for a in lat0] + [(r1 * np.cos(a), length + r1 * np.sin(a)) for a in lat1]
    phi = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    verts = [(0.0, 0.0, -r0)]
    for rad, z in rings:
        verts += [(rad * np.cos(p), depth * rad * np.sin(p), z) for p in phi]
    verts.append((0.0, 0.0, length + r1))
    return np.asarray(verts), _grid_faces(len(rings), n_around)


def _spow(w: NDArray, e: float) -> NDArray:
    return np.sign(w) * np.abs(w) ** e


# The palm, in the palm frame: knuckle line (x, z of the skin's distal edge), half-width and
# half-thickness along its length, and the pads on the palm side (centre x, z, sigma, height).
_KNUCKLE_EDGE = ((-0.046, 0.080), (-0.034, 0.094), (-0.011, 0.101), (0.011, 0.105), (0.033, 0.101), (0.045, 0.095))
_PALM_HEEL_Z = -0.012
_PALM_HALF_WIDTH = ((0.0, 0.036), (0.45, 0.042), (1.0, 0.0445))  # (fraction of length, m)
_PALM_BACK, _PALM_FRONT = 0.0100, 0.0110  # half-thickness behind and in front of the joint plane
_PALM_PADS = ((0.024, 0.022, 0.014, 0.0075),  # thenar, under the thumb
              (-0.028, 0.030, 0.013, 0.0045),  # hypothenar, on the little finger's side
              (0.000, 0.092, 0.030, 0.0025),  # the pads under the knuckles, where the finger webs start
              (0.004, 0.056, 0.014, -0.0025))  # the hollow of the palm


def palm_slab(n_around: int = 64, n_along: int = 40) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """A rounded slab: a superellipsoid bent to the palm's outline, thicker at the heel and the pads."""
    u = np.linspace(-np.pi / 2, np.pi / 2, n_along + 1)[1:-1]  # heel to knuckles, poles excluded
    v = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    U, V = np.meshgrid(u, v, indexing="ij")
    ring = _spow(np.cos(U), 0.35)  # boxy along the length, rounded at both ends
    X = ring * _spow(np.cos(V), 0.45)  # rounded-rectangle cross-section
    Y = ring * _spow(np.sin(V), 0.6)
    Z = (_spow(np.sin(U), 0.35) + 1) / 2  # 0 at the heel, 1 at the knuckles
    half_w = np.interp(Z, *zip(*_PALM_HALF_WIDTH))  # type: ignore[call-overload]  # mypy cannot type *zip
    x = X * half_w
    top = np.interp(x, *zip(*_KNUCKLE_EDGE))  # type: ignore[call-overload]
    z = _PALM_HEEL_Z + Z * (top - _PALM_HEEL_Z)
    front = _PALM_FRONT + sum(h * np.exp(-((x - cx) ** 2 + (z - cz) ** 2) / (2 * sig ** 2))
                              for cx, cz, sig, h in _PALM_PADS)
    back = _PALM_BACK * (1.2 - 0.45 * X ** 2)  # the back is domed across, highest over the middle finger
    y = np.where(Y > 0, Y * back, Y * front)  # +y is the back of the hand
    verts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    heel = (0.0, 0.0, _PALM_HEEL_Z - 0.0005)
    tip = (0.0, 0.0, float(np.interp(0.0, *zip(*_KNUCKLE_EDGE))) + 0.0005)  # type: ignore[call-overload]
    verts = np.vstack([heel, verts, tip])
    return verts, _grid_faces(n_along - 1, n_around)


def _grid_faces(n_rings: int, n_around: int) -> NDArray[np.int32]:
    """Triangles of a closed surface: vertex 0, n_rings rings of n_around, then the last vertex."""
    top = 1 + n_rings * n_around
    faces = []
    for j in range(n_around):
        k = (j + 1) % n_around
        faces.append((0, 1 + k, 1 + j))
        faces.append((top, 1 + (n_rings - 1) * n_around + j, 1 + (n_rings - 1) * n_around + k))
        for i in range(n_rings - 1):
            a, b = 1 + i * n_around, 1 + (i + 1) * n_around
            faces += [(a + j, a + k, b + k), (a + j, b + k, b + j)]
    return np.asarray(faces, dtype=np.int32)


def _finger_radii(finger: str) -> tuple[float, ...]:
    return tuple(FINGER_SCALE[finger] * r for r in FINGER_RADII)


def _meshes() -> dict[str, tuple[NDArray, NDArray]]:
    out = {"skin_palm": palm_slab(), "skin_wrist": tapered_capsule(0.028, 0.021, 0.037, depth=0.63)}
    for f in FINGER_SCALE:
        r = _finger_radii(f)
        for i, length in enumerate(SEGMENT_LENGTHS):
            out[f"skin_{f}{i}"] = tapered_capsule(r[i], r[i + 1], length, depth=FINGER_DEPTH)
        out[f"skin_{f}2"] = tapered_capsule(r[2], r[3], TIP_REACH - r[3], depth=FINGER_DEPTH)
    r = THUMB_RADII
    out["skin_th0"] = tapered_capsule(r[0], r[1], THUMB_LENGTHS[0], depth=0.9)
    out["skin_th1"] = tapered_capsule(r[1], r[2], THUMB_LENGTHS[1], depth=0.9)
    out["skin_th2"] = tapered_capsule(r[2], r[3], THUMB_TIP_REACH - r[3], depth=0.9)
    return out


def skin_texture(size: int = 256, contrast: float = 0.08, seed: int = 1) -> NDArray[np.uint8]:
    """Tileable mottled skin, near white (the material's colour tints it): size x size x 3 uint8.

    Band-limited noise made in the Fourier domain, so it wraps at the texture's edges."""
    rng = np.random.default_rng(seed)
    f = np.hypot(*np.meshgrid(np.fft.fftfreq(size), np.fft.fftfreq(size), indexing="ij")) * size
    spectrum = np.fft.fft2(rng.standard_normal((size, size))) / np.maximum(f, 1.0)  # 1/f: blotches and pores
    spectrum[(f < 4) | (f > 128)] = 0
    noise = np.fft.ifft2(spectrum).real
    shade = 0.97 + contrast * noise / noise.std() / 2
    rgb = np.clip(shade[..., None] * np.array([1.0, 0.98, 0.97]), 0, 1)  # darker spots lean red
    return np.round(rgb * 255).astype(np.uint8)


TEXTURE_TILE_M = 0.25  # skin the texture covers once: blotches of 3 cm down to pores of 2 mm


def _texcoords(verts: NDArray) -> NDArray:
    # A planar projection oblique to every segment's axis: no seams, and the noise hides its stretch.
    return np.column_stack([verts[:, 0] + 0.7 * verts[:, 1], verts[:, 2] + 0.7 * verts[:, 1]]) / TEXTURE_TILE_M


def add_skin_assets(spec: mujoco.MjSpec) -> None:
    tex = skin_texture()
    spec.add_texture(name="skin", type=mujoco.mjtTexture.mjTEXTURE_2D, width=tex.shape[1], height=tex.shape[0],
                     nchannel=3, data=tex.ravel().tolist())
    # Skin scatters light under its surface: matte, no highlight, and shadows that never go
    # black (the emission), which is what a camera sees of a hand in a lab. A glossy hand
    # halves MediaPipe's detection rate. MuJoCo 4.0 wants all 10 texture slots named.
    spec.add_material(name="skin", rgba=list(SKIN_RGBA), specular=0.0, shininess=0.1, emission=0.2,
                      reflectance=0.0, textures=["", "skin"] + [""] * 8)
    # Nails as matte as the skin round them: a glossy nail renders grey in the shade.
    spec.add_material(name="nail", rgba=list(NAIL_RGBA), specular=0.15, shininess=0.5, emission=0.25,
                      reflectance=0.0)
    for name, (verts, faces) in _meshes().items():
        spec.add_mesh(name=name, uservert=verts.ravel().tolist(), userface=faces.ravel().tolist(),
                      usertexcoord=_texcoords(verts).ravel().tolist(), smoothnormal=True)


def _visual(body: mujoco.MjsBody, material: str = "skin", **kw) -> None:
    body.add_geom(contype=0, conaffinity=0, group=1, material=material, **kw)


def _mesh(body: mujoco.MjsBody, mesh: str, **kw) -> None:
    _visual(body, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh, **kw)


def _nail(body: mujoco.MjsBody, half_width: float, reach: float, normal_axis: int, depth: float) -> None:
    """A fingernail on the distal phalanx's back, flush with the skin surface there."""
    pos = [0.0, 0.0, reach - 0.0085]
    pos[normal_axis] = depth
    size = [0.0, 0.0, 0.0068]
    size[normal_axis], size[1 - normal_axis] = 0.0014, half_width
    _visual(body, material="nail", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=size, pos=pos)


def dress_hand(spec: mujoco.MjSpec) -> None:
    """Add the skin to the bodies built by giver_hand.build_giver_hand."""
    add_skin_assets(spec)
    # The forearm: the same matte, textured skin as the hand, just over the forearm's collision
    # capsule (whose flat colour would otherwise end at the wrist like a doll's arm).
    _visual(spec.body("root"), type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.0323, 0.1202, 0], pos=[0, 0, -0.135])
    _mesh(spec.body("wrist"), "skin_wrist", pos=[0, 0, -0.015])
    palm = spec.body("palm")
    _mesh(palm, "skin_palm")
    # Thenar eminence: the muscle pad over the thumb's metacarpal, between it and the palm.
    _visual(palm, type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[0.014, 0.0115, 0.025], pos=[0.030, -0.004, 0.026],
            quat=[0.9763, 0, 0.2164, 0])
    # The little finger's metacarpal can cup the palm (LFJ4): its edge of the palm goes with it.
    _visual(spec.body("lfmetacarpal"), type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[0.009, 0.0095, 0.022],
            pos=[-0.018, 0, 0.030])
    for f, scale in FINGER_SCALE.items():
        # The metacarpal heads: the knuckles on the back of the hand, kept subtle (within about
        # a millimetre of the back's dome): raising them 2.7 mm more cut MediaPipe's back-view
        # detection rate from 84 % to 69 % (scripts/mediapipe_detection_rate.py, seeds 0 and 1).
        knuckle = spec.body(f"{f}knuckle")
        _visual(knuckle, type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[0.0098 * scale, 0.0098 * scale, 0.0105 * scale],
                pos=[0, -0.0005, -0.002])
        for i, part in enumerate(("proximal", "middle", "distal")):
            _mesh(spec.body(f"{f}{part}"), f"skin_{f}{i}")
        # The webs: skin between neighbouring fingers reaches about 1.5 cm past the knuckles on
        # the palm side, so the fingers part there and not at the knuckle line. They ride on
        # the proximal phalanx, as the web skin follows a bending finger.
        _visual(spec.body(f"{f}proximal"), type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
                size=[0.0125 * scale, 0.0085, 0.016], pos=[0, -0.002, 0.006])
        r = _finger_radii(f)
        _nail(spec.body(f"{f}distal"), 0.0058 * scale, TIP_REACH, 1, FINGER_DEPTH * r[3] + 0.0003)
    for i, part in enumerate(("proximal", "middle", "distal")):
        _mesh(spec.body(f"th{part}"), f"skin_th{i}")
    # The thumb's interphalangeal joint bends about y towards -x: its nail faces +x.
    _nail(spec.body("thdistal"), 0.0065, THUMB_TIP_REACH, 0, THUMB_RADII[3] + 0.0002)
