"""Random instances of the UMD part-affordance categories beyond the robot-to-human seed's 12, for
training the affordance segmenter only (they are not objects of any handover scene).

UMD's 17 tool categories include six the seed does not hand over: pot, saw, shears, shovel,
tenderizer, trowel and turner (a spatula with a turned blade). A segmenter meant for real
images should have seen their shapes: a turner's and a shovel's blade support, a trowel's is a
scoop, a tenderizer's head pounds, a saw's blade and a shear's cut, a pot contains. Conventions
as `sim.affordance_instances`: tools along x with the handle at -x, vessels open at +z, cm.
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from handoverkit.core.affordance import R2H_CATEGORIES
from handoverkit.core.errors import ConfigError
from handoverkit.sim.affordance_instances import _colour, category_instance
from handoverkit.sim.objects import (
    _ALONG_X,
    _ALONG_Y,
    Affordance,
    ObjectModel,
    ObjectPart,
    _box,
    _cyl,
    _q,
    _rod,
    _vessel,
)

_A = Affordance
UMD_EXTRA_CATEGORIES: tuple[str, ...] = ("pot", "saw", "shears", "shovel", "tenderizer", "trowel", "turner")


def _metal(rng: np.random.Generator) -> tuple[float, float, float, float]:
    v = rng.uniform(0.2, 0.88)  # from blackened or cast iron to polished steel
    return (v, v, v * rng.uniform(1.0, 1.06), 1.0)


def _handle(rng: np.random.Generator, length: float, width: float, *, z: float = 0.0) -> ObjectPart:
    if rng.uniform() < 0.5:
        return _box("handle", (length, width, width * rng.uniform(0.6, 1.0)), (-length / 2, 0, z))
    return _cyl("handle", width, length, (-length / 2, 0, z), _ALONG_X)


def _turner(rng):
    # Kitchen turners as UMD has them: a long slender handle, a flat blade, often one material
    # (wood, plastic) throughout, the blade's tip rounded or square, solid or slotted.
    hl, hw = rng.uniform(12.0, 24.0), rng.uniform(1.0, 2.2)
    bl, bw, tilt = rng.uniform(6.0, 12.0), rng.uniform(5.0, 9.5), rng.uniform(5.0, 30.0)
    style = rng.uniform()
    one = _colour(rng) if style < 0.5 else None  # one material throughout
    blade_rgba = one if one is not None else _metal(rng) if style < 0.75 else None
    handle_rgba = one if one is not None else _colour(rng) if blade_rgba is not None else None
    t = math.radians(tilt)
    handle = (_box("handle", (hl, hw, rng.uniform(0.4, 1.0)), (-hl / 2, 0, 0), rgba=handle_rgba) if rng.uniform() < 0.6
              else _rod("handle", (-hl + hw / 2, 0, 0), (-hw / 2, 0, 0), hw, rgba=handle_rgba))
    neck = _box("neck", (2.5, min(hw, 1.6), 0.3), (0.9, 0, -0.3), rgba=handle_rgba)
    cx, cz = 2.0 + bl / 2 * math.cos(t), -0.5 - bl / 2 * math.sin(t)
    tip = (cx + bl / 2 * math.cos(t), cz - bl / 2 * math.sin(t))
    quat = _q((0, 1, 0), tilt)
    if rng.uniform() < 0.4:  # slotted: strips with gaps between them
        n = int(rng.integers(3, 6))
        gap = rng.uniform(0.25, 0.5)
        strip = (bw - (n - 1) * gap) / n
        blade = [_box(f"blade-{k}", (bl, strip, 0.2), (cx, -bw / 2 + strip / 2 + k * (strip + gap), cz), quat,
                      _A.SUPPORT, rgba=blade_rgba) for k in range(n)]
        blade.append(_box("blade-base", (1.2, bw, 0.2), (cx - bl / 2 * math.cos(t), 0, cz + bl / 2 * math.sin(t)),
                          quat, _A.SUPPORT, rgba=blade_rgba))
    else:
        blade = [_box("blade", (bl, bw, 0.2), (cx, 0, cz), quat, _A.SUPPORT, rgba=blade_rgba)]
    if rng.uniform() < 0.6:  # a rounded tip
        blade.append(_cyl("blade-tip", bw, 0.2, (tip[0] - bw * 0.3 * math.cos(t), 0, tip[1] + bw * 0.3 * math.sin(t)),
                          quat, _A.SUPPORT, rgba=blade_rgba))
    return [handle, neck, *blade], rng.uniform(40, 160)


def _shovel(rng):
    hl, hd = rng.uniform(9.0, 16.0), rng.uniform(2.0, 3.2)
    bl, bw = rng.uniform(9.0, 15.0), rng.uniform(6.0, 10.0)
    # A wide blade bent up along its edges: two slabs meeting at a shallow angle.
    bend = rng.uniform(5.0, 15.0)
    off = bw / 4 * math.cos(math.radians(bend))
    rgba = _metal(rng) if rng.uniform() < 0.5 else _colour(rng)
    return [_cyl("handle", hd, hl, (-hl / 2, 0, 0), _ALONG_X),
            _box("blade-left", (bl, bw / 2, 0.25), (bl / 2 + 0.5, off, 0), _q((1, 0, 0), bend), _A.SUPPORT, rgba=rgba),
            _box("blade-right", (bl, bw / 2, 0.25), (bl / 2 + 0.5, -off, 0), _q((1, 0, 0), -bend), _A.SUPPORT,
                 rgba=rgba)], rng.uniform(100, 400)


def _trowel(rng):
    hl, hd = rng.uniform(8.0, 13.0), rng.uniform(2.0, 3.2)
    bl, bw = rng.uniform(8.0, 14.0), rng.uniform(4.0, 7.5)
    curl = rng.uniform(20.0, 40.0)  # a trowel's blade is a trough: it scoops
    off = bw / 4 * math.cos(math.radians(curl))
    rgba = _metal(rng)
    parts = [_cyl("handle", hd, hl, (-hl / 2, 0, 0), _ALONG_X),
             _rod("shank", (-0.2, 0, 0), (1.5, 0, -0.8), 0.8, rgba=rgba)]
    for side, sign in (("left", 1), ("right", -1)):
        parts.append(_box(f"blade-{side}", (bl, bw / 2, 0.2), (1.5 + bl / 2, sign * off, -1.0),
                          _q((1, 0, 0), sign * curl), _A.SCOOP, rgba=rgba))
        parts.append(_box(f"tip-{side}", (bl * 0.3, bw / 3, 0.2), (1.5 + bl * 1.05, sign * off * 0.5, -1.0),
                          _q((0, 0, 1), -sign * 30), _A.SCOOP, rgba=rgba))
    return parts, rng.uniform(80, 250)


def _tenderizer(rng):
    hl, hd = rng.uniform(14.0, 24.0), rng.uniform(1.8, 2.8)
    side, length = rng.uniform(3.0, 5.0), rng.uniform(6.0, 10.0)
    return [_cyl("handle", hd, hl, (-hl / 2, 0, 0), _ALONG_X),
            _box("head", (side, length, side), (side / 2 - 0.3, 0, 0), aff=_A.POUND, rgba=_metal(rng),
                 density_ratio=6)], rng.uniform(200, 600)


def _shears(rng):
    bl, bw, open_deg = rng.uniform(10.0, 20.0), rng.uniform(1.5, 3.0), rng.uniform(2.0, 20.0)
    hl, hd = rng.uniform(8.0, 14.0), rng.uniform(1.5, 2.6)
    a = math.radians(open_deg)
    rgba = _metal(rng)
    parts = []
    for sign, name in ((1, "upper"), (-1, "lower")):
        parts.append(_box(f"blade-{name}", (bl, bw, 0.25), (bl / 2 * math.cos(a), sign * bl / 2 * math.sin(a), 0.1 * sign),
                          _q((0, 0, 1), sign * open_deg), _A.CUT, rgba=rgba))
        end = (-hl * math.cos(a), -sign * hl * math.sin(a), 0.1 * sign)
        parts.append(_rod(f"handle-{name}", (0.0, 0.0, 0.1 * sign), end, hd))
    parts.append(_cyl("pivot", 1.0, 0.8, (0, 0, 0), rgba=rgba))
    return parts, rng.uniform(150, 500)


def _saw(rng):
    hl, hw = rng.uniform(9.0, 13.0), rng.uniform(2.5, 4.0)
    bl, bh = rng.uniform(20.0, 40.0), rng.uniform(5.0, 10.0)
    return [_box("handle", (hl, hw, hh := rng.uniform(8.0, 11.0)), (-hl / 2, 0, 0)),
            _box("blade", (bl, 0.15, bh), (bl / 2, 0, -hh / 2 + bh / 2), aff=_A.CUT, rgba=_metal(rng))], \
        rng.uniform(300, 700)


def _pot(rng):
    d, h = rng.uniform(12.0, 24.0), rng.uniform(7.0, 15.0)
    wall = rng.uniform(0.3, 0.6)
    parts = _vessel(d, d * rng.uniform(0.9, 1.0), h, wall, wall, n=int(rng.integers(12, 16)))
    if rng.uniform() < 0.5:  # a saucepan's long handle
        hl = rng.uniform(12.0, 20.0)
        parts.append(_cyl("handle", rng.uniform(1.8, 2.8), hl, (-d / 2 - hl / 2 + 0.5, 0, h * 0.85), _ALONG_X))
    else:  # two side lugs
        for sign in (1, -1):
            parts.append(_cyl(f"lug-{sign:+d}", rng.uniform(1.0, 1.8), rng.uniform(2.0, 3.5),
                              (0, sign * (d / 2 + 1.0), h * 0.85), _ALONG_Y))
    return parts, rng.uniform(400, 1500)


_BUILDERS: dict[str, Callable[[np.random.Generator], tuple[list[ObjectPart], float]]] = {
    "pot": _pot, "saw": _saw, "shears": _shears, "shovel": _shovel, "tenderizer": _tenderizer, "trowel": _trowel,
    "turner": _turner}
assert tuple(sorted(_BUILDERS)) == UMD_EXTRA_CATEGORIES
TRAINING_CATEGORIES: tuple[str, ...] = (*R2H_CATEGORIES, *UMD_EXTRA_CATEGORIES)


def tool_instance(category: str, rng: np.random.Generator) -> ObjectModel:
    """A random instance of any of the seed's 12 categories or UMD's further 7 (`TRAINING_CATEGORIES`)."""
    if category in R2H_CATEGORIES:
        return category_instance(category, rng)
    builder = _BUILDERS.get(category)
    if builder is None:
        raise ConfigError(f"unknown tool category {category!r}; accepted: {', '.join(TRAINING_CATEGORIES)}")
    parts, mass_g = builder(rng)
    return ObjectModel(name=f"{category}-instance", category=category, source="umd category", parts=tuple(parts),
                       mass_kg=float(mass_g) / 1000.0, rgba=_colour(rng), dark_or_shiny=category in ("saw", "shears"))


__all__ = ["TRAINING_CATEGORIES", "UMD_EXTRA_CATEGORIES", "tool_instance"]
