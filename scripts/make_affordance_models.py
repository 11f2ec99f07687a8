"""Make `src/handoverkit/perception/weights/affordance_models.npz`: labelled model clouds of the
robot-to-human objects (every registered object of the seed's 12 categories) and of a generic
tool, from the simulator's part geometry, with the seed's source-cloud keys.

    .venv/bin/python scripts/make_affordance_models.py [--points 2000] [--seed 0] [--out PATH]

Each visible part is sampled on its surface (area-weighted: boxes, cylinders, capsules, spheres,
ellipsoids analytically, mesh parts by their triangles), each point carries the part's UMD
affordance id and the outward normal; points that fall inside another part of the same object
(overlapping primitives, e.g. a hammer's face inside its head) are dropped, since no camera can
see them. What the sources are: `handoverkit.perception.affordance_models`.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.core.affordance import R2H_CATEGORIES, affordance_id
from handoverkit.core.errors import HandoverkitError
from handoverkit.core.geometry import quat_to_matrix
from handoverkit.perception.affordance_models import (
    DEFAULT_MODELS_PATH,
    GENERIC_UTILITY_LABEL,
    OBSERVATION_COMBINATIONS,
    LabelledCloud,
    load_affordance_models,
    save_affordance_models,
)
from handoverkit.sim.objects import OBJECTS, Affordance, ObjectModel, ObjectPart

RULE_CONTAINER = "paper-cup"
GENERIC_TOOL = "generic-tool"


def _area(p: ObjectPart) -> float:
    s = p.size_m
    if p.mesh is not None:
        v, f = p.mesh.vertices, p.mesh.faces
        return float(0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1).sum())
    if p.geom_type == "box":
        return 8.0 * (s[0] * s[1] + s[1] * s[2] + s[0] * s[2])
    if p.geom_type == "sphere":
        return 4.0 * math.pi * s[0] ** 2
    if p.geom_type == "cylinder":
        return 2.0 * math.pi * s[0] * 2.0 * s[1] + 2.0 * math.pi * s[0] ** 2
    if p.geom_type == "capsule":
        return 2.0 * math.pi * s[0] * 2.0 * s[1] + 4.0 * math.pi * s[0] ** 2
    a, b, c = s  # ellipsoid: Thomsen's approximation (within about 1%)
    k = 1.6075
    return 4.0 * math.pi * (((a * b) ** k + (a * c) ** k + (b * c) ** k) / 3.0) ** (1.0 / k)


def _unit_sphere(n: int, rng: np.random.Generator) -> NDArray[np.float64]:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _sample_local(p: ObjectPart, n: int, rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """n surface points and outward normals of part `p`, in the part's own frame."""
    s = np.asarray(p.size_m, dtype=float)
    if p.mesh is not None:
        v, f = p.mesh.vertices, p.mesh.faces
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        cross = np.cross(b - a, c - a)
        area = 0.5 * np.linalg.norm(cross, axis=1)
        k = rng.choice(len(f), size=n, p=area / area.sum())
        r1, r2 = np.sqrt(rng.uniform(size=(n, 1))), rng.uniform(size=(n, 1))
        pts = (1 - r1) * a[k] + r1 * (1 - r2) * b[k] + r1 * r2 * c[k]
        return pts, cross[k] / np.linalg.norm(cross[k], axis=1, keepdims=True)
    if p.geom_type == "box":
        areas = np.array([s[1] * s[2], s[1] * s[2], s[0] * s[2], s[0] * s[2], s[0] * s[1], s[0] * s[1]])
        face = rng.choice(6, size=n, p=areas / areas.sum())
        pts = rng.uniform(-1, 1, size=(n, 3)) * s
        axis, sign = face // 2, np.where(face % 2 == 0, 1.0, -1.0)
        pts[np.arange(n), axis] = sign * s[axis]
        normals = np.zeros((n, 3))
        normals[np.arange(n), axis] = sign
        return pts, normals
    if p.geom_type == "sphere":
        d = _unit_sphere(n, rng)
        return d * s[0], d
    if p.geom_type == "ellipsoid":
        # Sphere directions stretched onto the ellipsoid, thinned by the stretch of the area element.
        out_p: list[NDArray] = []
        out_n: list[NDArray] = []
        while sum(len(q) for q in out_p) < n:
            d = _unit_sphere(4 * n, rng)
            g = d / s  # gradient direction of the implicit surface at the stretched point
            w = np.linalg.norm(g, axis=1)
            keep = rng.uniform(size=len(d)) < w / w.max()
            out_p.append(d[keep] * s)
            out_n.append(g[keep] / w[keep, None])
        return np.concatenate(out_p)[:n], np.concatenate(out_n)[:n]
    r, h = s[0], s[1]
    side = 2 * math.pi * r * 2 * h
    ends = 2 * math.pi * r * r if p.geom_type == "cylinder" else 4 * math.pi * r * r
    on_side = rng.uniform(size=n) < side / (side + ends)
    th = rng.uniform(0, 2 * math.pi, size=n)
    pts = np.stack([r * np.cos(th), r * np.sin(th), rng.uniform(-h, h, size=n)], axis=1)
    normals = np.stack([np.cos(th), np.sin(th), np.zeros(n)], axis=1)
    m = ~on_side
    if p.geom_type == "cylinder":  # end discs
        rad = r * np.sqrt(rng.uniform(size=m.sum()))
        sign = np.where(rng.uniform(size=m.sum()) < 0.5, 1.0, -1.0)
        pts[m] = np.stack([rad * np.cos(th[m]), rad * np.sin(th[m]), sign * h], axis=1)
        normals[m] = np.stack([np.zeros(m.sum()), np.zeros(m.sum()), sign], axis=1)
    else:  # hemispherical caps
        d = _unit_sphere(int(m.sum()), rng)
        pts[m] = d * r + np.stack([np.zeros(m.sum()), np.zeros(m.sum()), np.sign(d[:, 2]) * h], axis=1)
        normals[m] = d
    return pts, normals


def _inside(p: ObjectPart, local: NDArray, margin_m: float = 2e-4) -> NDArray[np.bool_]:
    """Which points (in the part's frame) lie strictly inside the primitive; meshes claim none."""
    s = np.asarray(p.size_m, dtype=float)
    if p.mesh is not None:
        return np.zeros(len(local), dtype=bool)
    if p.geom_type == "box":
        return np.all(np.abs(local) < s - margin_m, axis=1)
    if p.geom_type == "sphere":
        return np.linalg.norm(local, axis=1) < s[0] - margin_m
    if p.geom_type == "ellipsoid":
        return np.sum((local / (s + 1e-12)) ** 2, axis=1) < (1 - margin_m / s.min()) ** 2
    radial = np.linalg.norm(local[:, :2], axis=1)
    if p.geom_type == "cylinder":
        return (radial < s[0] - margin_m) & (np.abs(local[:, 2]) < s[1] - margin_m)
    z = np.clip(local[:, 2], -s[1], s[1])  # capsule: distance to its segment
    return np.linalg.norm(local - np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1), axis=1) < s[0] - margin_m


def labelled_cloud(model: ObjectModel, n_points: int, rng: np.random.Generator, *, category: str | None = None
                   ) -> LabelledCloud:
    """About `n_points` visible-surface samples of `model` in its object frame, each with its part's affordance."""
    parts = [p for p in model.parts if p.visible]
    areas = np.array([_area(p) for p in parts])
    pts, normals, labels = [], [], []
    for p, a in zip(parts, areas):
        k = max(30, int(round(3 * n_points * a / areas.sum())))  # oversampled: the cut below evens it out
        local, n_local = _sample_local(p, k, rng)
        R, t = quat_to_matrix(np.array(p.quat_wxyz)), np.asarray(p.pos_m)
        world = local @ R.T + t
        hidden = np.zeros(len(world), dtype=bool)
        for q in parts:
            if q is not p:
                Rq, tq = quat_to_matrix(np.array(q.quat_wxyz)), np.asarray(q.pos_m)
                hidden |= _inside(q, (world - tq) @ Rq)
        pts.append(world[~hidden])
        normals.append(n_local[~hidden] @ R.T)
        labels.append(np.full(int((~hidden).sum()), affordance_id(p.affordance.value), dtype=np.uint8))
    P, N, L = np.concatenate(pts), np.concatenate(normals), np.concatenate(labels)
    keep = rng.choice(len(P), size=min(n_points, len(P)), replace=False)
    return LabelledCloud(points_m=P[keep], normals=N[keep], labels=L[keep], name=model.name,
                         category=category or model.category)


def generic_tool() -> ObjectModel:
    """The rule-based method's generic grasp cloud: a 13 cm handle towards -x, a flat 11 x 4 cm
    utility part towards +x (labelled GENERIC_UTILITY_LABEL until relabelled)."""
    utility = next(a for a in Affordance if affordance_id(a.value) == GENERIC_UTILITY_LABEL)
    q_x = (math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0)  # capsule axis (local z) onto x
    return ObjectModel(name=GENERIC_TOOL, category="generic", source="generic", mass_kg=0.2, rgba=(0.5, 0.5, 0.5, 1), parts=(
        ObjectPart(name="handle", geom_type="capsule", size_m=(0.011, 0.065), pos_m=(-0.075, 0.0, 0.0), quat_wxyz=q_x,
                   affordance=Affordance.GRASP),
        ObjectPart(name="utility", geom_type="box", size_m=(0.055, 0.02, 0.005), pos_m=(0.055, 0.0, 0.0),
                   affordance=utility)))


def make_models(n_points: int = 2000, seed: int = 0) -> tuple[dict[str, LabelledCloud], dict[str, str]]:
    rng = np.random.default_rng(seed)
    clouds = {name: labelled_cloud(OBJECTS.get(name), n_points, rng)
              for name in OBJECTS.names() if OBJECTS.get(name).category in R2H_CATEGORIES}
    clouds[GENERIC_TOOL] = labelled_cloud(generic_tool(), n_points, rng)
    sources = {"rule:grasp": GENERIC_TOOL, "rule:container": RULE_CONTAINER}
    for combo, ids, name in OBSERVATION_COMBINATIONS:
        if clouds[name].label_set != ids:
            raise HandoverkitError(f"the {combo} source {name!r} has affordances {sorted(clouds[name].label_set)}, "
                                   f"not {sorted(ids)}: update OBSERVATION_COMBINATIONS")
        sources[f"observation:{combo}"] = name
    return clouds, sources


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=2000, help="points per object (default 2000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(DEFAULT_MODELS_PATH))
    args = ap.parse_args(argv)
    try:
        clouds, sources = make_models(args.points, args.seed)
        save_affordance_models(args.out, clouds, sources)
        loaded = load_affordance_models(args.out)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for name, c in clouds.items():
        counts = ", ".join(f"{int(k)}: {int(v)}" for k, v in zip(*np.unique(c.labels, return_counts=True)))
        print(f"{name:12s} {c.category:9s} {len(c.points_m):5d} points, labels {{{counts}}}")
    print("sources: " + ", ".join(f"{k} = {v}" for k, v in sources.items()))
    print(f"{args.out}: {Path(args.out).stat().st_size / 1024:.0f} KiB, {len(loaded)} entries")
    return 0


if __name__ == "__main__":
    sys.exit(main())
