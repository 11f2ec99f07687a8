"""Random instances of the robot-to-human seed's 12 object categories, for the affordance segmenter.

AffNet-DR is trained on many shapes of each category, not on one object per category: each
builder here draws the category's proportions (lengths, widths, handle shapes, colours) from a
generator and assembles the parts with `sim.objects`' builders, labelling every part as the
category's registered object (`OBJECTS`, source "affordance category") labels it. Conventions are
those of `sim.objects`: long tools lie along x with the handle at -x, vessels stand with their
opening at +z. Sizes are drawn in cm.

Train and test instances come from disjoint seed ranges (`instance_rng`): a held-out test
instance is a parameter draw no training scene saw.
"""
from __future__ import annotations

import colorsys
import math
from collections.abc import Callable

import numpy as np

from handoverkit.core.affordance import R2H_CATEGORIES
from handoverkit.core.errors import ConfigError
from handoverkit.sim.objects import (
    _ALONG_X,
    _ALONG_Y,
    RGBA,
    Affordance,
    ObjectModel,
    ObjectPart,
    _box,
    _cyl,
    _ellipsoid,
    _loop,
    _q,
    _rod,
    _vessel,
)

TRAIN_SEED_BASE = 0
TEST_SEED_BASE = 10_000_000  # instance seeds of the held-out split start here: no overlap with training
_A = Affordance
_STEEL: RGBA = (0.75, 0.77, 0.8, 1.0)


def instance_rng(split: str, index: int) -> np.random.Generator:
    """The generator of instance `index` of split "train" or "test" (disjoint seed ranges)."""
    bases = {"train": TRAIN_SEED_BASE, "test": TEST_SEED_BASE}
    if split not in bases:
        raise ConfigError(f"unknown split {split!r}; accepted: train, test")
    if not 0 <= index < TEST_SEED_BASE:
        raise ConfigError(f"instance index must be in [0, {TEST_SEED_BASE}), got {index}")
    return np.random.default_rng([bases[split] + index, 0x5AFF])


def _colour(rng: np.random.Generator) -> RGBA:
    r, g, b = colorsys.hsv_to_rgb(rng.uniform(), rng.uniform(0.0, 0.9), rng.uniform(0.2, 0.95))
    return (r, g, b, 1.0)


def _metal(rng: np.random.Generator) -> RGBA:
    v = rng.uniform(0.55, 0.85)
    return (v, v, v * rng.uniform(1.0, 1.06), 1.0)


def _bottle(rng):
    d, h = rng.uniform(5.0, 8.5), rng.uniform(11.0, 22.0)
    neck_d = rng.uniform(2.2, min(3.4, d * 0.6))
    sh_h, neck_h = rng.uniform(1.0, 4.0), rng.uniform(1.0, 3.5)
    cap_h = rng.uniform(1.0, 2.2)
    parts = [_cyl("body", d, h, (0, 0, h / 2), aff=_A.WRAP_GRASP),
             _cyl("shoulder", rng.uniform(neck_d + 0.4, d - 0.3), sh_h, (0, 0, h + sh_h / 2), aff=_A.WRAP_GRASP),
             _cyl("neck", neck_d, neck_h, (0, 0, h + sh_h + neck_h / 2)),
             _cyl("cap", neck_d + rng.uniform(0.1, 0.6), cap_h, (0, 0, h + sh_h + neck_h + cap_h / 2), rgba=_colour(rng))]
    return parts, rng.uniform(200, 900)


def _bowl(rng):
    d_top = rng.uniform(11.0, 20.0)
    d_bot, h = d_top * rng.uniform(0.45, 0.7), d_top * rng.uniform(0.3, 0.45)
    wall, foot_h = rng.uniform(0.3, 0.7), rng.uniform(0.5, 1.2)
    parts = [_cyl("foot", d_bot * rng.uniform(0.7, 0.9), foot_h, (0, 0, foot_h / 2), aff=_A.WRAP_GRASP),
             *_vessel(d_top, d_bot, h, wall, wall, bottom=(0, 0, foot_h), n=int(rng.integers(10, 15)),
                      wall_aff=_A.CONTAIN)]
    return parts, rng.uniform(150, 600)


def _cup(rng):
    d_top, h = rng.uniform(6.0, 9.5), rng.uniform(6.5, 12.0)
    d_bot, wall = d_top * rng.uniform(0.65, 0.95), rng.uniform(0.15, 0.4)
    return _vessel(d_top, d_bot, h, wall, wall, n=int(rng.integers(10, 15))), rng.uniform(10, 200)


def _mug(rng):
    d, h = rng.uniform(6.5, 9.5), rng.uniform(7.0, 11.5)
    wall, rod = rng.uniform(0.35, 0.7), rng.uniform(0.7, 1.3)
    parts = _vessel(d, d * rng.uniform(0.85, 1.0), h, wall, wall + 0.1, n=int(rng.integers(10, 15)),
                    wall_aff=_A.CONTAIN)
    x0, reach = -d / 2 + 0.3, rng.uniform(2.0, 3.5)
    z_top, z_bot = h * rng.uniform(0.7, 0.85), h * rng.uniform(0.15, 0.3)
    if rng.uniform() < 0.5:  # a square handle
        pts = [(x0, 0, z_top), (x0 - reach, 0, z_top), (x0 - reach, 0, z_bot), (x0, 0, z_bot)]
    else:  # a rounded one: a half ring of links
        zc, rz = (z_top + z_bot) / 2, (z_top - z_bot) / 2
        pts = [(x0 - reach * math.sin(a), 0, zc + rz * math.cos(a)) for a in np.linspace(0, math.pi, 6)]
    parts += [_rod(f"handle-{k}", pts[k], pts[k + 1], rod) for k in range(len(pts) - 1)]
    return parts, rng.uniform(200, 450)


def _hammer(rng):
    L, w, t = rng.uniform(20.0, 34.0), rng.uniform(2.0, 3.4), rng.uniform(1.6, 2.8)
    head_w, head_l, head_t = rng.uniform(2.2, 3.6), rng.uniform(7.0, 13.0), rng.uniform(2.2, 3.4)
    steel = dict(aff=_A.POUND, rgba=_metal(rng), density_ratio=10)
    handle = (_box("handle", (L, w, t), (-L / 2, 0, 0)) if rng.uniform() < 0.5
              else _cyl("handle", max(w, t), L, (-L / 2, 0, 0), _ALONG_X))
    off = rng.uniform(-0.25, 0.1) * head_l
    face_d = head_t * rng.uniform(0.85, 1.0)
    parts = [handle, _box("head", (head_w, head_l, head_t), (head_w / 2 - 0.5, off, 0), **steel),
             _cyl("face", face_d, rng.uniform(1.0, 2.0), (head_w / 2 - 0.5, off + head_l / 2 + 0.5, 0), _ALONG_Y,
                  **steel)]
    return parts, rng.uniform(300, 800)


def _knife(rng):
    hl, hw, ht = rng.uniform(8.0, 13.0), rng.uniform(1.5, 2.6), rng.uniform(1.0, 2.0)
    bl, bw = rng.uniform(8.0, 22.0), rng.uniform(1.6, 4.5)
    handle = (_box("handle", (hl, hw, ht), (-hl / 2, 0, 0)) if rng.uniform() < 0.6
              else _cyl("handle", max(hw, ht), hl, (-hl / 2, 0, 0), _ALONG_X))
    z = -ht / 2 + 0.15
    blade = dict(aff=_A.CUT, rgba=_metal(rng), density_ratio=5)
    parts = [handle, _box("blade", (bl * 0.8, bw, 0.2), (bl * 0.4, 0, z), **blade),
             # a tip slanting in from the back: a knife, not a ruler
             _box("tip", (bl * 0.28, bw * 0.6, 0.2), (bl * 0.85, -bw * 0.18, z), _q((0, 0, 1), 12), **blade)]
    return parts, rng.uniform(30, 200)


def _ladle(rng):
    d_top = rng.uniform(6.0, 11.0)
    depth, rod = d_top * rng.uniform(0.35, 0.55), rng.uniform(0.8, 1.4)
    hl, rise = rng.uniform(16.0, 30.0), rng.uniform(1.5, 5.0)
    cx = d_top / 2
    parts = [_rod("handle", (-hl, 0, rod / 2), (0.3, 0, depth - rise * 0.2), rod),
             *_vessel(d_top, d_top * rng.uniform(0.5, 0.75), depth, 0.15, 0.15, bottom=(cx, 0, 0), n=10,
                      prefix="bowl-", wall_aff=_A.SCOOP)]
    return parts, rng.uniform(80, 250)


def _mallet(rng):
    hl, hd = rng.uniform(18.0, 32.0), rng.uniform(1.8, 3.2)
    head_d, head_l = rng.uniform(4.5, 8.0), rng.uniform(7.0, 13.0)
    parts = [_cyl("handle", hd, hl, (-hl / 2, 0, -head_d / 2 + hd / 2), _ALONG_X),
             _cyl("head", head_d, head_l, (head_d / 2 - 0.3, 0, 0), _ALONG_Y, aff=_A.POUND, rgba=_colour(rng),
                  density_ratio=1.8)]
    return parts, rng.uniform(250, 800)


def _scissors(rng):
    bl, bw, open_deg = rng.uniform(6.0, 13.0), rng.uniform(1.0, 1.8), rng.uniform(1.0, 12.0)
    lw, lh, rod = rng.uniform(1.6, 2.8), rng.uniform(1.0, 1.8), rng.uniform(0.5, 0.9)
    blade = dict(aff=_A.CUT, rgba=_metal(rng), density_ratio=6)
    a = math.radians(open_deg)
    parts = [
        _box("blade-lower", (bl, bw, 0.2), (bl / 2 * math.cos(a), -bl / 2 * math.sin(a), -0.2), _q((0, 0, 1), -open_deg),
             **blade),
        _box("blade-upper", (bl, bw, 0.2), (bl / 2 * math.cos(a), bl / 2 * math.sin(a), 0.0), _q((0, 0, 1), open_deg),
             **blade),
        _cyl("pivot", 0.9, 0.6, (0, 0, -0.1), rgba=blade["rgba"]),
    ]
    sx = rng.uniform(2.5, 4.5)
    ly = lh + rng.uniform(0.2, 0.9)
    parts += [_rod("shank-left", (-0.3, 0.3, 0), (-sx, ly - lh / 2, 0), rod),
              _rod("shank-right", (-0.3, -0.3, 0), (-sx, -ly + lh / 2, 0), rod),
              *_loop("loop-left", -sx - lw, ly, lw, lh, rod), *_loop("loop-right", -sx - lw, -ly, lw, lh, rod)]
    return parts, rng.uniform(40, 150)


def _scoop(rng):
    tl, tw, th = rng.uniform(5.0, 11.0), rng.uniform(4.0, 8.0), rng.uniform(2.0, 4.0)
    hl, hd = rng.uniform(7.0, 14.0), rng.uniform(1.2, 2.4)
    t = 0.2
    parts = [_box("trough-base", (tl, tw, t), (tl / 2, 0, -th / 2 + t / 2), aff=_A.SCOOP),
             _box("trough-left", (tl, t, th), (tl / 2, tw / 2 - t / 2, 0), aff=_A.SCOOP),
             _box("trough-right", (tl, t, th), (tl / 2, -tw / 2 + t / 2, 0), aff=_A.SCOOP),
             _box("trough-back", (t, tw, th), (t / 2, 0, 0), aff=_A.SCOOP),
             _rod("handle", (-hl, 0, -th / 2 + hd / 2), (-0.2, 0, rng.uniform(-0.5, 1.0)), hd)]
    return parts, rng.uniform(50, 200)


def _spatula(rng):
    hl, hw, ht = rng.uniform(10.0, 20.0), rng.uniform(1.5, 2.8), rng.uniform(0.8, 1.8)
    nl = rng.uniform(1.0, 4.0)
    bl, bw = rng.uniform(6.0, 13.0), rng.uniform(4.5, 9.5)
    z = -ht / 2 + 0.1
    parts = [_box("handle", (hl, hw, ht), (-hl / 2, 0, 0)),
             _box("neck", (nl, min(hw, 1.5), 0.3), (nl / 2, 0, z + 0.05)),
             _box("blade", (bl, bw, 0.2), (nl + bl / 2, 0, z), aff=_A.SUPPORT,
                  rgba=_metal(rng) if rng.uniform() < 0.6 else None)]
    return parts, rng.uniform(40, 150)


def _spoon(rng):
    hl, hw = rng.uniform(9.0, 17.0), rng.uniform(0.8, 1.8)
    bl, bw, bh = rng.uniform(4.0, 8.0), rng.uniform(2.8, 5.0), rng.uniform(0.7, 1.4)
    parts = [_box("handle", (hl, hw, 0.3), (-hl / 2, 0, -bh / 2 + 0.15)),
             _ellipsoid("bowl", (bl, bw, bh), (bl / 2 - 0.3, 0, 0), aff=_A.SCOOP)]
    return parts, rng.uniform(20, 80)


_BUILDERS: dict[str, Callable[[np.random.Generator], tuple[list[ObjectPart], float]]] = {
    "bottle": _bottle, "bowl": _bowl, "cup": _cup, "hammer": _hammer, "knife": _knife, "ladle": _ladle,
    "mallet": _mallet, "mug": _mug, "scissors": _scissors, "scoop": _scoop, "spatula": _spatula, "spoon": _spoon}
assert tuple(_BUILDERS) == R2H_CATEGORIES
_DARK = {"bottle", "knife", "ladle", "scissors", "scoop", "spoon"}  # as the registered objects


def category_instance(category: str, rng: np.random.Generator, *, name: str | None = None) -> ObjectModel:
    """A new random instance of `category` (one of R2H_CATEGORIES), drawn from `rng`."""
    builder = _BUILDERS.get(category)
    if builder is None:
        raise ConfigError(f"unknown object category {category!r}; accepted: {', '.join(R2H_CATEGORIES)}")
    parts, mass_g = builder(rng)
    return ObjectModel(name=name or f"{category}-instance", category=category, source="affordance category",
                       parts=tuple(parts), mass_kg=float(mass_g) / 1000.0, rgba=_colour(rng),
                       dark_or_shiny=category in _DARK)


__all__ = ["TEST_SEED_BASE", "TRAIN_SEED_BASE", "category_instance", "instance_rng"]
