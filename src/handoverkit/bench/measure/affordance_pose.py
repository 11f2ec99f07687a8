"""Accuracy of the affordance-aware ICP pose (the affordance seed, 000, III-B) on rendered
robot-to-human views, against the simulator's truth.

    .venv/bin/python -m handoverkit.bench.measure.affordance_pose [--views 200] [--seed 0] [--out DIR]

Each view: the "robot-to-human-hammer" scene recomposed with one of the robot-to-human objects
(every registered object of the seed's 12 categories, in turn) lying at a random table x, y and
yaw, seen by the scene's "table" camera (a RealSense D435 with its depth noise; dark or shiny
objects lose readings). The object's pixels with a depth reading are back-projected into the
world, each with an affordance id: the ground truth (segmentation geom -> part -> affordance)
and, when `perception/weights/affordance.pt` exists, the learned segmenter's (its labelled pixels
whose points lie 3 mm to 40 cm above the table top and within 30 cm of the labelled points'
median: pass-through filters any pipeline can apply, used for both label sources).

Affordance ICP (world frame, up = +z) then runs from three sources: the object's own model; the
observation-based method's source for the affordances seen (one of seven); the rule-based
method's (one of two). Against the truth (xpos / xquat of body "object"):

- translation error of the object frame's origin (own model only: a generic source's origin is
  another object's);
- rotation error: the full angle, except for the rotationally symmetric bottle, bowl and cups,
  where it is the angle between the z axes (own model only);
- up-axis error: the angle between estimated and true object z, every source;
- handle end identified: the estimated object -x within 90 deg of the true one, for objects whose
  rule has a handle (tools, mug, ladle), every source.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from handoverkit.core.affordance import R2H_CATEGORIES, affordance_id
from handoverkit.core.errors import ConfigError, HandoverkitError, PerceptionError
from handoverkit.core.geometry import Pose
from handoverkit.grasping.orientation import CATEGORY_AFFORDANCES, rule_checks
from handoverkit.perception.affordance_icp import AffordanceICPConfig, affordance_icp, present_labels, select_source
from handoverkit.perception.affordance_models import LabelledCloud, load_affordance_models
from handoverkit.perception.pointcloud import deproject_pixels
from handoverkit.sim.objects import OBJECTS
from handoverkit.sim.scene import TABLE_TOP_M, build_scene
from handoverkit.sim.scenes import compose
from handoverkit.sim.world import SimWorld

SCENE, CAMERA = "robot-to-human-hammer", "table"
SEGMENTER_WEIGHTS = Path(__file__).resolve().parents[2] / "perception" / "weights" / "affordance.pt"
SYMMETRIC = ("bottle", "bowl", "cup")  # rotationally symmetric about z: only the z axis is defined
TABLE_XY_M = ((0.10, 0.38), (-0.38, -0.05))  # where the table camera sees the object clear of the arm
SOURCES = ("own model", "observation source", "rule source")
MIN_LABEL_PIXELS = 30  # an affordance with fewer points is not "seen" (select_source)


def r2h_objects() -> tuple[str, ...]:
    return tuple(n for n in OBJECTS.names() if OBJECTS.get(n).category in R2H_CATEGORIES)


def view_world(i: int, name: str, rng: np.random.Generator) -> SimWorld:
    """View i's world; a placement from which the object slid off the table (a long tool near the
    edge) is drawn again."""
    (x0, x1), (y0, y1) = TABLE_XY_M
    for _ in range(20):
        config = replace(compose(SCENE, object=name), table_object_xy_m=(float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))),
                         table_object_yaw_rad=float(rng.uniform(-math.pi, math.pi)))
        world = SimWorld(build_scene(config), seed=i)
        if world.data.xpos[world.object_body][2] > TABLE_TOP_M:
            return world
        world.close()
    raise ConfigError(f"no placement of {name!r} on the table within {TABLE_XY_M} m keeps it there")


def affordance_lut(world: SimWorld) -> NDArray[np.uint8]:
    """Geom id -> UMD affordance id of the object's parts (0 elsewhere)."""
    lut = np.zeros(world.model.ngeom + 1, dtype=np.uint8)
    parts = {p.name: p for p in world.scene.obj.parts}
    for g in world.object_geoms:
        lut[g] = affordance_id(parts[world.model.geom(g).name.removeprefix("object/")].affordance.value)
    return lut


def labelled_points(frame, labels: NDArray, keep: NDArray[np.bool_]) -> tuple[NDArray, NDArray]:
    """World points and ids of the pixels in `keep` with a label and a depth reading, 3 mm to 40 cm above the table."""
    v, u = np.nonzero(keep & (labels > 0) & (frame.depth_m > 0))
    pts = frame.T_world_camera.transform_points(deproject_pixels(u, v, frame.depth_m[v, u], frame.intrinsics))
    z = pts[:, 2] - TABLE_TOP_M
    ok = (z > 0.003) & (z < 0.4)
    pts, lab = pts[ok], labels[v, u][ok].astype(np.uint8)
    if len(pts):
        near = np.linalg.norm(pts - np.median(pts, axis=0), axis=1) < 0.3
        pts, lab = pts[near], lab[near]
    return pts, lab


def _angle_deg(a: NDArray, b: NDArray) -> float:
    return math.degrees(math.acos(float(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))))


def pose_errors(est: Pose, truth: Pose, category: str, *, own: bool) -> dict[str, float]:
    Re, Rt = est.rotation, truth.rotation
    out = {"up_err_deg": _angle_deg(Re[:, 2], Rt[:, 2])}
    if rule_checks(CATEGORY_AFFORDANCES[category])[0]:
        out["handle_ok"] = float(_angle_deg(-Re[:, 0], -Rt[:, 0]) < 90.0)
    if own:
        out["t_err_cm"] = 100 * float(np.linalg.norm(np.subtract(est.position_m, truth.position_m)))
        out["r_err_deg"] = out["up_err_deg"] if category in SYMMETRIC else math.degrees(
            math.acos(float(np.clip((np.trace(Rt.T @ Re) - 1) / 2, -1, 1))))
    return out


@dataclass
class Cell:
    """Samples of one (labels, source) row."""

    values: dict[str, list[float]] = field(default_factory=dict)
    runs: int = 0
    failures: int = 0

    def add(self, errors: dict[str, float]) -> None:
        for k, v in errors.items():
            self.values.setdefault(k, []).append(v)

    def stat(self, key: str, rate: bool = False) -> str:
        v = self.values.get(key, [])
        if not v:
            return "n/a"
        if rate:
            return f"{100 * np.mean(v):.1f}% ({int(np.sum(v))}/{len(v)})"
        return f"{np.median(v):.2f} / {np.percentile(v, 90):.2f}"


@dataclass(kw_only=True)
class AffordancePoseAccuracy:
    views: int
    label_sources: list[str]
    cells: dict[tuple[str, str], Cell]
    per_object: dict[str, Cell]
    log_path: Path

    def summary_lines(self) -> list[str]:
        head = (f"{'labels':8s} {'source':19s} {'runs':>5s} {'fail':>4s}  {'transl. cm med/p90':>18s}  "
                f"{'rot. deg med/p90':>17s}  {'up-axis deg med/p90':>19s}  {'handle end right':>18s}  {'ms med':>6s}")
        lines = [f"{self.views} views of {SCENE} recomposed (camera {CAMERA}), labels: {', '.join(self.label_sources)}", head]
        for (labels, source), c in self.cells.items():
            lines.append(f"{labels:8s} {source:19s} {c.runs:5d} {c.failures:4d}  {c.stat('t_err_cm'):>18s}  "
                         f"{c.stat('r_err_deg'):>17s}  {c.stat('up_err_deg'):>19s}  {c.stat('handle_ok', True):>18s}  "
                         f"{c.stat('ms').split(' / ')[0]:>6s}")
        lines.append("per object (true labels, own model): rotation deg med/p90; translation cm med/p90; handle end right")
        for name, c in sorted(self.per_object.items()):
            lines.append(f"  {name:10s} n={c.runs:3d} fail={c.failures}  rot {c.stat('r_err_deg'):>13s}  "
                         f"transl {c.stat('t_err_cm'):>11s}  handle {c.stat('handle_ok', True)}")
        lines.append(f"per-view results: {self.log_path}")
        return lines


def measure_affordance_pose(views: int = 200, seed: int = 0, out: Path | str = "runs/affordance_pose",
                            progress: bool = True) -> AffordancePoseAccuracy:
    if views < 1:
        raise ConfigError(f"views must be at least 1, got {views}")
    models = load_affordance_models()
    segmenter = None
    label_sources = ["true"]
    if SEGMENTER_WEIGHTS.is_file():
        from handoverkit.perception.affordance_segmenter import AffordanceSegmenter

        segmenter, label_sources = AffordanceSegmenter(), ["true", "learned"]
    config = AffordanceICPConfig(up_m=(0.0, 0.0, 1.0))
    names = r2h_objects()
    cells = {(ls, s): Cell() for ls in label_sources for s in SOURCES}
    per_object = {n: Cell() for n in names}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    log_path = out / "views.jsonl"
    with log_path.open("w") as log:
        for i in tqdm(range(views), desc="affordance pose", unit="view", disable=not progress):
            name = names[i % len(names)]
            world = view_world(seed * 100000 + i, name, rng)
            frame, seg = world.render(CAMERA, noise=True, segmentation=True)
            truth = world.ground_truth().object_pose
            category = world.scene.obj.category
            lut = affordance_lut(world)
            object_px = np.isin(seg, list(world.object_geoms))
            label_images = {"true": lut[np.where(seg >= 0, seg, world.model.ngeom)]}
            if segmenter is not None:
                label_images["learned"] = np.asarray(segmenter.segment(frame.rgb, frame.depth_m), dtype=np.uint8)
            row: dict[str, object] = {"view": i, "object": name, "pixels": int(object_px.sum())}
            for ls, image in label_images.items():
                keep = object_px if ls == "true" else np.ones_like(object_px)
                pts, lab = labelled_points(frame, image, keep)
                seen = present_labels(lab, MIN_LABEL_PIXELS)
                row[f"{ls} labels seen"] = sorted(seen)
                for source_name in SOURCES:
                    cell = cells[(ls, source_name)]
                    cell.runs += 1
                    if ls == "true" and source_name == "own model":
                        per_object[name].runs += 1
                    try:
                        source: LabelledCloud = models[name] if source_name == "own model" else select_source(
                            seen, "observation" if source_name.startswith("observation") else "rule", models)
                        t0 = time.perf_counter()
                        est = affordance_icp(pts, lab, source, config=config)
                        ms = 1000 * (time.perf_counter() - t0)
                    except PerceptionError as exc:
                        cell.failures += 1
                        if ls == "true" and source_name == "own model":
                            per_object[name].failures += 1
                        row[f"{ls}/{source_name}"] = {"error": str(exc)}
                        continue
                    errors = pose_errors(est.T_frame_object, truth, category, own=source.name == name)
                    errors["ms"] = ms
                    cell.add(errors)
                    if ls == "true" and source_name == "own model":
                        per_object[name].add(errors)
                    row[f"{ls}/{source_name}"] = {"source": source.name, **{k: round(v, 4) for k, v in errors.items()},
                                                 "rmse_mm": round(1000 * est.rmse_m, 2), "inliers": round(est.inlier_fraction, 3)}
            log.write(json.dumps(row) + "\n")
            log.flush()
            world.close()
    return AffordancePoseAccuracy(views=views, label_sources=label_sources, cells=cells, per_object=per_object,
                                  log_path=log_path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--views", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="runs/affordance_pose", help="folder for the per-view JSON lines")
    args = ap.parse_args(argv)
    try:
        result = measure_affordance_pose(args.views, args.seed, args.out)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(result.summary_lines()))
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["AffordancePoseAccuracy", "affordance_lut", "labelled_points", "measure_affordance_pose", "pose_errors", "view_world"]
