"""The dexterous seed's Table I (002, Sec. VII-A) as `handoverkit experiment dex-sim`: AHG-Net's grasps
on partial views, executed and hold-tested in MuJoCo, per taxonomy and overall.

Per object and view: the object at a seeded random pose (gravity off), one of the data set's four
depth cameras (`dex_data.views`; view v uses camera v % 4), its partial cloud in that camera's
optical frame, AHG-Net with normals estimated towards the camera; per taxonomy the k best points by
graspable score (rank 0 = best), each grasp executed as the data set's were: the free hand's tcp at
`point - depth * normal` with the predicted orientation, closed from the taxonomy's initial to its
final joints until contact, then DexGraspBench's hold test (`dex_data.hold_test`: 10 x mass along
+-x, +-y, +-z for 2 s each, < 5 cm and < 15 deg; initial penetration > 1 cm rejected).

Rows: per taxonomy; "all (w/o taxonomy ranking)", the seed's "w/o Taxonomy" row: the k best over
every (point, taxonomy) pair of the same net (a subset of the per-taxonomy grasps, so nothing more
is simulated); with `--model-no-taxonomy`, the one-head ablation net: its grasp closes the taxonomy
whose initial-to-final joint path passes nearest to its predicted joints. Top-1: the rank-0 grasps'
success rate; top-5: over all five ranks (the seed's H^5).

Objects: the novel test objects, validation training objects (objects the net was not trained on,
by index: `--val-objects`), or a user's meshes (`--objects DIR|FILE`, `--size-m`). `--out` gets one
JSON line per grasp, appended and flushed as it runs (a rerun skips what is there), and report.md.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
import zlib
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.experiments.base import OfflineExperiment
from handoverkit.bench.experiments.registry import register_offline_experiment
from handoverkit.core.errors import ConfigError, HandoverkitError

# Seed Table I: success rate %, penetration (val, test); the seed gives no unit for penetration.
SEED_TABLE1 = {"parallel_extension": (79.98, 74.06, 6.20, 7.02), "pen_pinch": (89.21, 83.38, 9.19, 12.04),
               "palmar_pinch": (85.11, 80.71, 9.06, 11.19), "precision_sphere": (81.75, 82.66, 6.33, 7.08),
               "large_wrap": (75.24, 77.76, 5.74, 6.43), "all": (84.27, 80.13, 6.81, 8.21)}
ALL = "all"  # the w/o taxonomy ranking of the per-taxonomy net
NO_TAX = "no-taxonomy net"
RANDOM = "random"  # --model random: the baseline without a net


def load_objects(a: argparse.Namespace) -> list[tuple[str, Any]]:
    """(split, ObjectModel) pairs to evaluate, in order."""
    from handoverkit.sim.procedural_objects import novel_objects, training_object

    out: list[tuple[str, Any]] = []
    if a.objects:
        from handoverkit.sim.mesh_objects import MESH_SUFFIXES, mesh_object

        root = Path(a.objects)
        if not root.exists():
            raise ConfigError(f"--objects {a.objects!r} does not exist; give a folder of .obj/.stl meshes or one file")
        files = [root] if root.is_file() else sorted(p for p in root.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
        if not files:
            raise ConfigError(f"--objects {a.objects!r} holds no .obj or .stl file")
        out = [("user", mesh_object(f, size_m=a.size_m, mass_kg=a.mass_kg)) for f in files[: a.objects_limit]]
        return out
    if a.split in ("novel", "both"):
        out += [("novel", o) for o in novel_objects()[: a.objects_limit]]
    if a.split in ("val", "both"):
        from handoverkit.learning.dex_data.export import parse_range

        out += [("val", training_object(i, a.seed)) for i in parse_range(a.val_objects)[: a.objects_limit]]
    return out


def nearest_taxonomy(joints_rad: NDArray[np.float64], taxes: Sequence[Any]) -> Any:
    """The taxonomy whose straight initial-to-final joint path passes nearest to `joints_rad`."""
    def dist(t: Any) -> float:
        d = t.final - t.initial
        s = float(np.clip((joints_rad - t.initial) @ d / (d @ d), 0.0, 1.0))
        return float(np.linalg.norm(joints_rad - t.initial - s * d))
    return min(taxes, key=dist)


def random_prediction(cloud_c: NDArray[np.float64], rng: np.random.Generator) -> Any:
    """The baseline `--model random`: the net's 256 points and normals, random scores, the data set's
    depth (2 cm) and the hand straight against the normal at a random roll; no learning at all."""
    from types import SimpleNamespace

    from handoverkit.core.geometry import matrix_to_quat
    from handoverkit.learning.ahg.predict import estimate_normals, resample_indices
    from handoverkit.learning.dex_data.annotate import approach_tcp
    from handoverkit.learning.dex_data.export import snake
    from handoverkit.learning.dex_data.taxonomy import TAXONOMIES

    idx = resample_indices(len(cloud_c), 256, cloud_c)
    pts = cloud_c[idx]
    nrm = estimate_normals(pts, cloud_c, viewpoint_m=np.zeros(3))
    n_tax = len(TAXONOMIES)
    quat = np.array([[matrix_to_quat(approach_tcp(p, n, 0.0, rng.uniform(0, 2 * np.pi))[1]) for _ in range(n_tax)]
                     for p, n in zip(pts, nrm)])
    return SimpleNamespace(taxonomies=tuple(snake(t.name) for t in TAXONOMIES), points_m=pts, normals=nrm,
                           source_index=idx, score=rng.uniform(size=(len(pts), n_tax)),
                           depth_m=np.full((len(pts), n_tax), 0.02), quat_wxyz=quat, joints_rad=np.zeros((len(pts), n_tax, 20)))


def view_grasps(model: Any, obj: Any, view: int, seed: int, top_k: int) -> Iterator[dict[str, Any]]:
    """For view `view` of `obj`: per net output the top_k grasps as object-frame tcp poses. The pose is
    seeded by the object's name, so a view is the same whichever objects run beside it."""
    from handoverkit.core.geometry import quat_to_matrix
    from handoverkit.learning.ahg.predict import predict_grasps
    from handoverkit.learning.dex_data.export import camera_optical_pose
    from handoverkit.learning.dex_data.views import random_pose, render_partial_clouds

    rng = np.random.default_rng([seed, zlib.crc32(obj.name.encode()), view, 11])
    pos, quat = random_pose(rng)
    cloud_w = render_partial_clouds(obj, pos, quat, rng)[view % 4]
    eye, R_wc = camera_optical_pose(view)
    if len(cloud_w) < 16:
        return
    cloud_c = (cloud_w - eye) @ R_wc
    pred = (predict_grasps(model, cloud_c, viewpoint_m=np.zeros(3), max_candidates=0) if model != RANDOM
            else random_prediction(cloud_c, rng))
    R_wo = quat_to_matrix(quat)
    pairs = []
    for t, name in enumerate(pred.taxonomies):
        seen: set[int] = set()
        for i in np.argsort(-pred.score[:, t], kind="stable"):
            if len(seen) == top_k:
                break
            if int(pred.source_index[i]) in seen:
                continue
            seen.add(int(pred.source_index[i]))
            tcp_c = pred.points_m[i] - pred.depth_m[i, t] * pred.normals[i]
            R_tcp = R_wo.T @ R_wc @ quat_to_matrix(pred.quat_wxyz[i, t])
            pairs.append({"output": name, "rank": len(seen) - 1, "score": float(pred.score[i, t]),
                          "tcp_pos_m": R_wo.T @ (R_wc @ tcp_c + eye - pos), "R_tcp": R_tcp,
                          "joints_rad": pred.joints_rad[i, t]})
    order = sorted(range(len(pairs)), key=lambda j: -pairs[j]["score"])
    for overall, j in enumerate(order):
        pairs[j]["overall_rank"] = overall if overall < top_k else None
    yield from pairs


def read_grasps(path: Path) -> list[dict[str, Any]]:
    """The complete lines of a grasps.jsonl (a line cut by a crash is skipped: that grasp runs again)."""
    rows = []
    for line in path.read_text().splitlines() if path.exists() else []:
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return rows


def _done(path: Path) -> set[tuple]:
    return {(r["model"], r["net"], r["split"], r["object"], r["view"], r["output"], r["rank"]) for r in read_grasps(path)}


def evaluate(a: argparse.Namespace, nets: dict[str, tuple[str, Any]], objects: list[tuple[str, Any]], out: Path) -> Path:
    from handoverkit.learning.dex_data.export import snake
    from handoverkit.learning.dex_data.hold_test import GraspWorld, tcp_to_base
    from handoverkit.learning.dex_data.taxonomy import TAXONOMIES

    by_name = {snake(t.name): t for t in TAXONOMIES}
    results = out / "grasps.jsonl"
    done = _done(results)
    with results.open("a") as f:
        if results.stat().st_size and not results.read_bytes().endswith(b"\n"):
            f.write("\n")  # a line cut by a crash stays alone on its line
        for split, obj in objects:
            world = None
            for view in range(a.views):
                for net, (ref, model) in nets.items():
                    todo = [g for g in view_grasps(model, obj, view, a.seed, a.top_k)
                            if (ref, net, split, obj.name, view, g["output"], g["rank"]) not in done]
                    for g in todo:
                        world = world or GraspWorld(obj)
                        tax = by_name.get(g["output"]) or nearest_taxonomy(g["joints_rad"], TAXONOMIES)
                        p_base, R_base = tcp_to_base(g["tcp_pos_m"], g["R_tcp"])
                        t0 = time.perf_counter()
                        res = world.try_grasp(p_base, R_base, tax.initial, tax.final, hold_s=a.hold_s)
                        rec = {"model": ref, "net": net, "split": split, "object": obj.name, "view": view, "output": g["output"],
                               "taxonomy": snake(tax.name), "rank": g["rank"], "overall_rank": g["overall_rank"],
                               "score": round(g["score"], 4), "success": bool(res.success),
                               "penetration_m": round(float(res.penetration_m), 5), "reason": res.reason,
                               "seconds": round(time.perf_counter() - t0, 3)}
                        f.write(json.dumps(rec) + "\n")
                        f.flush()
    return results


def _rate(rows: list[dict], key: str = "success") -> str:
    return f"{100 * np.mean([r[key] for r in rows]):.1f} ({len(rows)})" if rows else "-"


def _pen(rows: list[dict]) -> str:
    return f"{1000 * np.mean([r['penetration_m'] for r in rows]):.2f}" if rows else "-"


def report(results: Path, a: argparse.Namespace, seconds: float) -> str:
    models = {"ahg": a.model, NO_TAX: a.model_no_taxonomy}
    rows = [r for r in read_grasps(results) if models.get(r["net"]) == r["model"]]  # this run's models only
    splits = [s for s in ("val", "novel", "user") if any(r["split"] == s for r in rows)]
    head = ["row"] + [f"{s} {k}" for s in splits for k in ("top-1 %", "top-5 %", "pen. mm")]
    head += ["seed val %", "seed test %", "seed pen. val / test"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    names = sorted({r["output"] for r in rows if r["net"] == "ahg"}, key=lambda n: list(SEED_TABLE1).index(n)
                   if n in SEED_TABLE1 else 99)
    groups: list[tuple[str, Any]] = [(n, lambda r, n=n: r["net"] == "ahg" and r["output"] == n) for n in names]
    groups.append((f"{ALL} (w/o taxonomy ranking)", lambda r: r["net"] == "ahg" and r["overall_rank"] is not None))
    if any(r["net"] == NO_TAX for r in rows):
        groups.append((NO_TAX + " (--no-taxonomy)", lambda r: r["net"] == NO_TAX))
    for label, keep in groups:
        cells = [label.replace("_", " ")]
        rk = "overall_rank" if label.startswith(ALL) else "rank"
        for s in splits:
            sel = [r for r in rows if keep(r) and r["split"] == s]
            cells += [_rate([r for r in sel if r[rk] == 0]), _rate(sel), _pen(sel)]
        seed = SEED_TABLE1.get(label.split(" ")[0])
        cells += [f"{seed[0]:.2f}", f"{seed[1]:.2f}", f"{seed[2]:.2f} / {seed[3]:.2f}"] if seed else ["", "", ""]
        lines.append("| " + " | ".join(cells) + " |")
    reasons: dict[str, int] = {}
    for r in rows:
        reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
    text = (f"# dex-sim: AHG-Net grasps hold-tested in MuJoCo (seed 002, Table I)\n\n"
            f"Command: `{a.command}`  \nModel: {a.model}"
            + (f"; ablation: {a.model_no_taxonomy}" if a.model_no_taxonomy else "")
            + f"  \n{len({(r['split'], r['object']) for r in rows})} objects, {a.views} view(s) each, top-{a.top_k} "
            f"per taxonomy, hold {a.hold_s} s per push; {len(rows)} grasps; this run {seconds:.0f} s\n\n"
            "Cells: success % (grasps); penetration: mean initial hand-object overlap in mm. The seed's "
            "Table I gives one success rate per row (its top-5 ranking) and no unit for penetration.\n\n"
            + "\n".join(lines) + "\n\nOutcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(reasons.items())) + "\n")
    (results.parent / "report.md").write_text(text)
    return text


def _parser(prog: str) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=prog, description="AHG-Net's grasps on partial views, hold-tested in MuJoCo "
                                 "(seed 002 Table I)")
    ap.add_argument("--model", default="ahg-sim", help="shipped weights name, a .pt path, or random "
                    "(the baseline: random points, straight against the normal, random roll; default ahg-sim)")
    ap.add_argument("--model-no-taxonomy", help="a net trained with --no-taxonomy: the one-head ablation row")
    ap.add_argument("--split", choices=("novel", "val", "both"), default="both", help="objects (default both)")
    ap.add_argument("--val-objects", default="90:100", help="training-generator indices held out of training")
    ap.add_argument("--objects", help="a folder of your own .obj/.stl meshes (or one file) instead")
    ap.add_argument("--size-m", type=float, help="scale each mesh so its longest side is this many metres")
    ap.add_argument("--mass-kg", type=float, default=0.2, help="mass of each user mesh (default 0.2)")
    ap.add_argument("--objects-limit", type=int, help="at most this many objects per split")
    ap.add_argument("--views", "--trials", dest="views", type=int, default=2, help="partial views per object")
    ap.add_argument("--top-k", type=int, choices=(1, 5), default=5, help="grasps per taxonomy (default 5)")
    ap.add_argument("--hold-s", type=float, default=2.0, help="seconds per push of the hold test (default 2)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the poses (and of the val objects)")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    ap.add_argument("--out", default="runs/experiments/dex-sim", help="folder of grasps.jsonl and report.md")
    return ap


def main(argv: list[str] | None = None, prog: str = "handoverkit experiment dex-sim") -> int:
    from handoverkit.messages import fail

    argv = list(sys.argv[1:] if argv is None else argv)
    a = _parser(prog).parse_args(argv)
    a.command = " ".join([prog, *argv])
    try:
        if a.views < 1 or a.hold_s <= 0 or a.threads < 1 or (a.objects_limit is not None and a.objects_limit < 1):
            raise ConfigError("--views, --threads and --objects-limit must be >= 1 and --hold-s > 0")
        if a.size_m is not None and not (math.isfinite(a.size_m) and 0.01 <= a.size_m <= 0.5):
            raise ConfigError(f"--size-m must be a hand-held size in [0.01, 0.5] m, got {a.size_m}")
        import torch

        from handoverkit.learning.ahg.predict import load_model

        torch.set_num_threads(a.threads)
        nets: dict[str, tuple[str, Any]] = {"ahg": (a.model, RANDOM if a.model == RANDOM else load_model(a.model))}
        if a.model_no_taxonomy:
            nets[NO_TAX] = (a.model_no_taxonomy, load_model(a.model_no_taxonomy))
            if nets[NO_TAX][1].config.per_taxonomy:
                raise ConfigError(f"--model-no-taxonomy {a.model_no_taxonomy} was trained per taxonomy")
        objects = load_objects(a)
        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        results = evaluate(a, nets, objects, out)
        print(report(results, a, time.perf_counter() - t0))
    except HandoverkitError as exc:
        return fail(str(exc))
    return 0


register_offline_experiment(OfflineExperiment(
    "dex-sim", "dexterous seed, Table I: AHG-Net's grasps hold-tested in MuJoCo per taxonomy", main))

__all__ = ["SEED_TABLE1", "evaluate", "load_objects", "main", "nearest_taxonomy", "read_grasps", "report", "view_grasps"]

