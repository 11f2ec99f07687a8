"""Domain randomisation for data generation: textures, colours, lighting, camera pose, hand pose.

Two halves, because MuJoCo compiles poses into the model but lets appearance change afterwards:
- `randomize_config` varies what is compiled: the giver's hand pose (offer point, roll, pitch)
  and every camera's pose. Build the scene from the returned config.
- `randomize_appearance` repaints a compiled model in place: procedural textures on the floor,
  table and sky, colours of the object, table and sleeve, a human skin tone, and the lights.
  Call it before the world's first render (renderers upload textures when they are created);
  `SimWorld.close()` drops the renderers, so a repainted model is uploaded afresh.

Ground truth is untouched: segmentation, keypoints and poses stay exact under any randomisation.
Everything is drawn from the generator passed in, so a seed reproduces a data set.
"""
from __future__ import annotations

import colorsys
from dataclasses import dataclass, replace
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Vec3
from handoverkit.sim.config import SceneConfig

# Adult skin tones from very light to very dark (sRGB, 0-1); the giver is drawn from all of them,
# so that anything trained on these images does not learn a single skin colour.
SKIN_TONES = np.array([
    (0.96, 0.80, 0.69), (0.92, 0.72, 0.60), (0.86, 0.64, 0.52), (0.78, 0.57, 0.44),
    (0.68, 0.48, 0.36), (0.56, 0.38, 0.27), (0.45, 0.30, 0.21), (0.34, 0.23, 0.16),
])
PATTERNS = ("flat", "checker", "stripes", "blotches")


@dataclass(frozen=True, kw_only=True)
class RandomizationConfig:
    """How much to vary; a zero or False switches that part off."""

    textures: bool = True
    colours: bool = True
    skin_tone: bool = True
    lighting: bool = True
    light_intensity_range: tuple[float, float] = (0.35, 1.0)  # diffuse of the key light, 0-1
    camera_position_m: float = 0.03  # uniform, per axis
    camera_look_at_m: float = 0.04  # uniform, per axis: a few degrees of pointing
    hand_position_m: float = 0.05  # uniform, per axis, of the offer point
    hand_roll_deg: float = 25.0
    hand_pitch_deg: float = 15.0

    def __post_init__(self) -> None:
        lo, hi = self.light_intensity_range
        if not 0.0 <= lo <= hi <= 1.5:
            raise ConfigError(f"light_intensity_range must satisfy 0 <= low <= high <= 1.5, got {self.light_intensity_range}")
        for name, limit in (("camera_position_m", 0.3), ("camera_look_at_m", 0.3), ("hand_position_m", 0.2),
                            ("hand_roll_deg", 60.0), ("hand_pitch_deg", 45.0)):
            v = getattr(self, name)
            if not 0.0 <= v <= limit:
                raise ConfigError(f"{name} must be in [0, {limit}], got {v}")


def _jitter(v, amplitude: float, rng: np.random.Generator) -> tuple[float, float, float]:
    return cast(Vec3, tuple(float(x) for x in np.asarray(v, float) + rng.uniform(-amplitude, amplitude, 3)))


def randomize_config(config: SceneConfig, rng: np.random.Generator,
                     rc: RandomizationConfig = RandomizationConfig()) -> SceneConfig:
    """The scene with the giver's hand pose and every camera pose varied (before compiling).

    Offer points that would leave the validated workspace are clipped back into it, so the
    result always builds.
    """
    cameras = tuple(replace(c, position_m=_jitter(c.position_m, rc.camera_position_m, rng),
                            look_at_m=_jitter(c.look_at_m, rc.camera_look_at_m, rng))
                    for c in config.cameras)
    giver = config.giver
    if giver is not None:
        p = np.asarray(_jitter(giver.object_position_m, rc.hand_position_m, rng))
        p[2] = np.clip(p[2], 0.82, 1.45)
        r = np.hypot(p[0], p[1])
        p[:2] *= np.clip(r, 0.27, 0.83) / r
        giver = replace(giver, object_position_m=cast(Vec3, tuple(float(x) for x in p)),
                        roll_deg=float(np.clip(giver.roll_deg + rng.uniform(-rc.hand_roll_deg, rc.hand_roll_deg), -60, 60)),
                        pitch_deg=float(np.clip(giver.pitch_deg + rng.uniform(-rc.hand_pitch_deg, rc.hand_pitch_deg), -45, 45)))
    return replace(config, cameras=cameras, giver=giver)


def _random_colour(rng: np.random.Generator, *, saturation=(0.2, 0.9), value=(0.25, 0.95)) -> NDArray[np.float64]:
    return np.array(colorsys.hsv_to_rgb(rng.uniform(), rng.uniform(*saturation), rng.uniform(*value)))


def procedural_texture(width: int, height: int, rng: np.random.Generator) -> NDArray[np.uint8]:
    """An RGB image of one of PATTERNS in two random colours, with fine per-pixel noise."""
    a, b = _random_colour(rng), _random_colour(rng)
    y, x = np.mgrid[0:height, 0:width]
    pattern = PATTERNS[rng.integers(len(PATTERNS))]
    if pattern == "flat":
        t = np.zeros((height, width))
    elif pattern == "checker":
        n = int(rng.integers(2, 9))
        t = ((x * n // width + y * n // height) % 2).astype(float)
    elif pattern == "stripes":
        angle, period = rng.uniform(0, np.pi), rng.uniform(4, 32)
        t = 0.5 + 0.5 * np.sin(2 * np.pi * (x * np.cos(angle) + y * np.sin(angle)) / period)
    else:  # smooth blotches: coarse noise, upsampled
        coarse = rng.uniform(size=(int(rng.integers(3, 9)),) * 2)
        iy = (y * coarse.shape[0] // height).clip(0, coarse.shape[0] - 1)
        ix = (x * coarse.shape[1] // width).clip(0, coarse.shape[1] - 1)
        t = coarse[iy, ix]
    img = (1 - t)[..., None] * a + t[..., None] * b
    img += rng.normal(0, rng.uniform(0.0, 0.05), img.shape)
    return (np.clip(img, 0, 1) * 255).astype(np.uint8)


def _geoms_of(model: mujoco.MjModel, prefix: str) -> list[int]:
    return [g for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name.startswith(prefix)]


def randomize_appearance(model: mujoco.MjModel, rng: np.random.Generator,
                         rc: RandomizationConfig = RandomizationConfig()) -> None:
    """Repaint a compiled scene model in place (see the module docstring for when to call it)."""
    if rc.textures:
        for t in range(model.ntex):
            w, h, c = int(model.tex_width[t]), int(model.tex_height[t]), int(model.tex_nchannel[t])
            if c not in (3, 4):
                continue
            img = procedural_texture(w, h, rng)
            if c == 4:
                img = np.concatenate([img, np.full((h, w, 1), 255, np.uint8)], axis=2)
            adr = int(model.tex_adr[t])
            model.tex_data[adr:adr + w * h * c] = img.reshape(-1)
        for mat in range(model.nmat):
            model.mat_texrepeat[mat] = rng.uniform(1, 10, 2)
    if rc.colours:
        # A geom colour other than MuJoCo's default grey overrides its material's, so one write
        # recolours plain and textured geoms alike.
        # Most objects are one colour; some (a hammer, a marker) have differently coloured parts.
        parts_differ = rng.uniform() < 0.3
        colour = _random_colour(rng, saturation=(0.0, 1.0), value=(0.15, 1.0))
        for g in _geoms_of(model, "object"):
            model.geom_rgba[g, :3] = _random_colour(rng, saturation=(0.0, 1.0), value=(0.15, 1.0)) if parts_differ else colour
        sleeve = [g for g in range(model.ngeom) if model.geom(g).name.endswith("sleeve")]
        for g in sleeve:
            model.geom_rgba[g, :3] = _random_colour(rng)
    if rc.skin_tone:
        tone = SKIN_TONES[rng.integers(len(SKIN_TONES))] * rng.uniform(0.92, 1.05)
        for g in _geoms_of(model, "giver/"):
            if model.geom_rgba[g, 3] > 0 and not model.geom(g).name.endswith("sleeve"):
                model.geom_rgba[g, :3] = np.clip(tone, 0, 1)
        for mat in range(model.nmat):
            if model.material(mat).name.startswith("giver/"):
                model.mat_rgba[mat, :3] = np.clip(tone, 0, 1)
    if rc.lighting:
        lo, hi = rc.light_intensity_range
        for light in range(model.nlight):
            level = rng.uniform(lo, hi) * (1.0 if light == 0 else 0.5)
            tint = 1.0 + rng.uniform(-0.08, 0.08, 3)  # warm to cool white
            model.light_diffuse[light] = np.clip(level * tint, 0, 1)
            model.light_pos[light] += rng.uniform(-0.5, 0.5, 3)
            d = model.light_dir[light] + rng.uniform(-0.3, 0.3, 3)
            d[2] = -abs(d[2]) - 0.3  # lights stay above the scene, shining down
            model.light_dir[light] = d / np.linalg.norm(d)
        model.vis.headlight.ambient[:] = rng.uniform(0.05, 0.3)
        model.vis.headlight.diffuse[:] = rng.uniform(0.1, 0.5)

