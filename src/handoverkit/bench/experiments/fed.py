"""The federated parallel-jaw seed's training-scheme evaluation (001 Sec. III-D, Fig. 4) and its
method comparison (Sec. III-E, Table III) on the generated HANet sites:

- fed-train: Fed-HANet under two FedAvg schedules (the seed's 5E x 10R and 10E x 5R, shortened to
  E x R and 2E x R/2 by --epochs/--rounds: the same epochs per client), centralised training on the
  union of the sites (R x E epochs), the six fine-tuning orders (one site after another, R x E / 3
  epochs each, at least one) and Fed-HANet-Depth (FedAvg, E x R, depth stream only); grasp-point
  success per test set and round (OUT/report.md, OUT/fig4.png, OUT/results.json).
- fed-compare: Table III: grasp-point success per test set of trained models (default the shipped
  fed-hanet and fed-hanet-depth) and a geometric baseline, the object pixel farthest from the hand.

The data carry no hand mask, so the geometric baseline segments one: the foreground is what stands
1.5 cm or more in front of the dominant surface (bed, table; RANSAC on inverse depth), or valid
depth nearer than 0.75 m (the seed's clip) when no surface dominates; the hand is its
skin-coloured pixels (perception.skin, YCbCr);
the object is the foreground component that is not hand and touches the hand's dilation (the
largest component when no hand is seen); its grasp point is the object pixel farthest from the
hand (the object's innermost pixel without a hand) and theta the object's minor axis (PCA).

Importing this module registers the two and runs nothing; torch and Flower load inside the functions.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from handoverkit.bench.experiments.base import OfflineExperiment
from handoverkit.bench.experiments.registry import register_offline_experiment
from handoverkit.core.errors import ConfigError

__all__ = ["SEED_FIGURES", "SITES", "TESTS", "fed_compare", "fed_train", "geometric_grasp", "main_fed_compare",
           "main_fed_train", "site_dir"]

SITES = ("office", "medbed", "multiview")  # the seed's subsets 1, 2, 3
TESTS = ("test-rotated", "test-upright", "test-table", "test-clutter")  # HA-Rotated, HA-Upright, YCB-Obj, ARC
DATA_ROOTS = ("runs/hanet_data", "runs/hanet_tests_seed", "runs/hanet_data_small")  # first complete wins
SEED_FIGURES: dict[str, Any] = {"finetune_min": ("2-1-3", 0.2292), "finetune_max": ("2-3-1", 0.8333),
                "rotated_depth_only": 0.63, "rotated_fed_hanet": 0.94}


def site_dir(name: str, roots: Sequence[str | Path] = DATA_ROOTS) -> Path:
    """The first complete folder of a site (its generator wrote stats.json last) under the roots."""
    for root in roots:
        folder = Path(root) / name
        if (folder / "stats.json").is_file():
            return folder
    raise ConfigError(f"no complete HANet data for {name!r} under {', '.join(map(str, roots))} "
                      f"(make it with `handoverkit dataset hanet --site {name} --out DIR`)")


def _best(rows: Sequence[Mapping[str, Any]], key: str) -> dict[str, float]:
    """Per test set, the success of the last row (largest `key`)."""
    last: dict[str, tuple[float, float]] = {}
    for r in rows:
        t = Path(r["test_set"]).name
        if t not in last or r[key] >= last[t][0]:
            last[t] = (r[key], r["success"])
    return {t: v[1] for t, v in last.items()}


def _fed(out: Path, sites: Sequence[Path], tests: Sequence[Path], rounds: int, epochs: int,
         depth_only: bool = False) -> list[dict]:
    from handoverkit.learning.hanet.federated.simulate import run_simulation

    return run_simulation(sites=sites, tests=tests, out=out, rounds=rounds, local_epochs=epochs, quiet=True,
                          extra={"backbone": "cpu", "depth-only": depth_only}, timeout_s=1500.0)


def fed_train(*, out: str | Path, rounds: int = 4, epochs: int = 1, seed: int = 0,
              sites: Sequence[str | Path] | None = None, tests: Sequence[str | Path] | None = None) -> dict[str, Any]:
    from handoverkit.learning.hanet.federated.simulate import read_history
    from handoverkit.learning.hanet.model import HANetConfig
    from handoverkit.learning.hanet.train import TrainConfig, train_centralised, train_sequential

    if rounds < 1 or epochs < 1:
        raise ConfigError(f"rounds and epochs must be >= 1, got {rounds} and {epochs}")
    out = Path(out)
    site_dirs = [Path(s) for s in sites] if sites else [site_dir(s) for s in SITES]
    test_dirs = [Path(t) for t in tests] if tests else [site_dir(t) for t in TESTS]
    total = rounds * epochs
    cpu = HANetConfig(backbone="cpu")
    curves: dict[str, list[tuple[int, dict[str, float]]]] = {}
    final: dict[str, dict[str, float]] = {}
    seconds: dict[str, float] = {}

    def per_round(rows: list[dict], key: str, scale: int) -> list[tuple[int, dict[str, float]]]:
        steps = sorted({r[key] for r in rows})
        return [(k * scale, {Path(r["test_set"]).name: r["success"] for r in rows if r[key] == k}) for k in steps]

    schedules = {f"Fed-HANet ({epochs}E x {rounds}R)": (rounds, epochs),
                 f"Fed-HANet ({2 * epochs}E x {max(1, rounds // 2)}R)": (max(1, rounds // 2), 2 * epochs)}
    for name, (r, e) in schedules.items():
        t0 = time.perf_counter()
        rows = _fed(out / f"fed_{e}e{r}r", site_dirs, test_dirs, r, e)
        seconds[name] = time.perf_counter() - t0
        curves[name], final[name] = per_round(rows, "round", e), _best(rows, "round")
    t0 = time.perf_counter()
    rows = _fed(out / "fed_depth", site_dirs, test_dirs, rounds, epochs, depth_only=True)
    seconds["Fed-HANet-Depth"] = time.perf_counter() - t0
    curves["Fed-HANet-Depth"], final["Fed-HANet-Depth"] = per_round(rows, "round", epochs), _best(rows, "round")
    t0 = time.perf_counter()
    train_centralised(site_dirs, test_dirs, out / "centralised", model_config=cpu,
                      train_config=TrainConfig(epochs=total, seed=seed))
    rows = read_history(out / "centralised" / "history.jsonl")
    seconds["Centralised"] = time.perf_counter() - t0
    curves["Centralised"], final["Centralised"] = per_round(rows, "epoch", 1), _best(rows, "epoch")
    per_site = max(1, total // 3)
    for order in itertools.permutations((1, 2, 3)):
        name = "Finetune-" + "-".join(map(str, order))
        t0 = time.perf_counter()
        train_sequential([site_dirs[i - 1] for i in order], test_dirs, out / name.lower(), model_config=cpu,
                         train_config=TrainConfig(epochs=per_site, seed=seed))
        rows = read_history(out / name.lower() / "history.jsonl")
        seconds[name] = time.perf_counter() - t0
        final[name] = _best(rows, "stage")
    result = {"rounds": rounds, "epochs": epochs, "finetune_epochs_per_site": per_site, "final": final,
              "curves": {k: [[x, v] for x, v in c] for k, c in curves.items()}, "seconds": seconds,
              "sites": [str(s) for s in site_dirs], "tests": [str(t) for t in test_dirs]}
    _write_json(out / "results.json", result)
    _plot_fig4(out / "fig4.png", curves, final)
    (out / "report.md").write_text(_fed_train_report(result))
    return result


def _write_json(path: Path, obj: object) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2))
    tmp.replace(path)


def _table(final: Mapping[str, Mapping[str, float]], tests: Sequence[str]) -> list[str]:
    lines = ["| method | " + " | ".join(tests) + " |", "|---|" + "---|" * len(tests)]
    for name, row in final.items():
        lines.append(f"| {name} | " + " | ".join(f"{100 * row[t]:.1f} %" if t in row else "-" for t in tests) + " |")
    return lines


def _fed_train_report(r: Mapping[str, Any]) -> str:
    tests = [Path(t).name for t in r["tests"]]
    fine = {k: v.get("test-rotated", float("nan")) for k, v in r["final"].items() if k.startswith("Finetune")}
    lo, hi = min(fine, key=fine.__getitem__), max(fine, key=fine.__getitem__)
    s = SEED_FIGURES
    lines = [f"# fed-train: grasp-point success per test set ({r['epochs']} local epochs x {r['rounds']} rounds)", "",
             *_table(r["final"], tests), "",
             f"Fine-tuning on test-rotated: {100 * fine[lo]:.1f} % ({lo}) to {100 * fine[hi]:.1f} % ({hi}); "
             f"seed: {100 * s['finetune_min'][1]:.2f} % ({s['finetune_min'][0]}) to "
             f"{100 * s['finetune_max'][1]:.2f} % ({s['finetune_max'][0]}).",
             f"Depth-only on test-rotated: {100 * r['final']['Fed-HANet-Depth'].get('test-rotated', float('nan')):.1f} %"
             f" (seed 63 %); with RGB (first schedule): "
             f"{100 * next(iter(r['final'].values())).get('test-rotated', float('nan')):.1f} % (seed 94 %).",
             "", "Seconds per method: " + ", ".join(f"{k} {v:.0f}" for k, v in r["seconds"].items()), ""]
    return "\n".join(lines)


def _plot_fig4(path: Path, curves: Mapping[str, list], final: Mapping[str, Mapping[str, float]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    tests = sorted({t for c in curves.values() for _, row in c for t in row}, key=lambda t: (t != "test-rotated", t))
    fig, axes = plt.subplots(1, len(tests), figsize=(4.2 * len(tests), 3.6), squeeze=False)
    for ax, test in zip(axes[0], tests):
        for name, c in curves.items():
            ax.plot([x for x, _ in c], [100 * row.get(test, math.nan) for _, row in c], marker="o", ms=3, label=name)
        for name, row in final.items():
            if name.startswith("Finetune") and test in row:
                ax.axhline(100 * row[test], color="grey", lw=0.6, ls=":")
        ax.set_title(f"{test} (dotted: the six fine-tuning orders)", fontsize=8)
        ax.set_xlabel("epochs per client (FL round x local epochs)")
        ax.set_ylabel("grasp-point success (%)")
        ax.set_ylim(0, 100)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _support_plane_mask(depth_m: np.ndarray, rng: np.random.Generator, margin_m: float = 0.015) -> np.ndarray | None:
    """Pixels at least `margin_m` nearer than the dominant surface (bed, table, wall), or None when no
    surface holds 30 % of the image. A plane's inverse depth is affine in (u, v), so RANSAC fits that."""
    vs, us = np.nonzero(depth_m > 0)
    if vs.size < 50:
        return None
    inv = 1.0 / depth_m[vs, us]
    design = np.stack([us, vs, np.ones_like(us)], axis=1).astype(np.float64)
    best, best_n = None, 0
    for _ in range(60):
        pick = rng.choice(vs.size, 3, replace=False)
        try:
            coef = np.linalg.solve(design[pick], inv[pick])
        except np.linalg.LinAlgError:
            continue
        z_plane = 1.0 / np.maximum(design @ coef, 1e-6)
        n = int((np.abs(z_plane - 1.0 / inv) < 0.01).sum())
        if n > best_n:
            best, best_n = coef, n
    if best is None or best_n < 0.3 * depth_m.size:
        return None
    h, w = depth_m.shape
    uu, vv = np.meshgrid(np.arange(w), np.arange(h))
    z_plane = 1.0 / np.maximum(best[0] * uu + best[1] * vv + best[2], 1e-6)
    return (depth_m > 0) & (depth_m < z_plane - margin_m)


def geometric_grasp(rgb: np.ndarray, depth_m: np.ndarray, seed: int = 0) -> tuple[int, int, int] | None:
    """(theta index, v, u) of the object pixel farthest from the hand, or None without foreground."""
    from scipy import ndimage

    from handoverkit.perception.skin import skin_mask

    fg = _support_plane_mask(depth_m, np.random.default_rng(seed))
    if fg is None or fg.sum() < 10:
        fg = (depth_m > 0) & (depth_m < 0.75)
    if not fg.any():
        return None
    hand = skin_mask(rgb, roi=fg)
    obj = fg & ~ndimage.binary_dilation(hand, iterations=1)
    labels, n = ndimage.label(obj)
    if n == 0:
        return None
    sizes = ndimage.sum(obj, labels, index=np.arange(1, n + 1))
    pick = int(np.argmax(sizes)) + 1
    if hand.any():
        near = np.unique(labels[ndimage.binary_dilation(hand, iterations=3) & obj])
        near = near[near > 0]
        if near.size:
            pick = int(near[np.argmax(sizes[near - 1])])
    mask = labels == pick
    # Inside the object (away from its border) and away from the hand: the product of both distances.
    inner = ndimage.distance_transform_edt(mask)
    away = ndimage.distance_transform_edt(~hand) if hand.any() else np.ones_like(inner)
    score = np.where(mask & (inner >= min(2.0, inner.max())), away, -1.0)
    v, u = np.unravel_index(int(np.argmax(score)), score.shape)
    vs, us = np.nonzero(mask)
    cov = np.cov(np.stack([us, -vs]).astype(float)) if vs.size > 2 else np.eye(2)
    minor = np.linalg.eigh(cov)[1][:, 0]  # the jaws close across the object's narrow side
    theta = math.degrees(math.atan2(minor[1], minor[0]))
    thetas = (0.0, 45.0, 90.0, -45.0)
    k = min(range(4), key=lambda i: abs((theta - thetas[i] + 90) % 180 - 90))
    return k, int(v), int(u)


def fed_compare(*, out: str | Path, models: Mapping[str, str] | None = None,
                tests: Sequence[str | Path] | None = None) -> dict[str, Any]:
    from handoverkit.learning.hanet.dataset import load_site
    from handoverkit.learning.hanet.predict import load_model
    from handoverkit.learning.hanet.train import evaluate

    out = Path(out)
    models = dict(models or {"Fed-HANet": "fed-hanet", "Fed-HANet-Depth": "fed-hanet-depth"})
    test_dirs = [Path(t) for t in tests] if tests else [site_dir(t) for t in TESTS]
    data = {t.name: load_site(t) for t in test_dirs}
    final: dict[str, dict[str, float]] = {}
    for name, ref in models.items():
        model = load_model(ref)
        final[name] = {t: evaluate(model, d).success for t, d in data.items()}
    geo: dict[str, float] = {}
    for t, d in data.items():
        hits = scored = 0
        for i in range(len(d)):
            lab = d.labels[i]
            if not (lab == 1).any():
                continue
            scored += 1
            g = geometric_grasp(d.rgb[i], d.depth_m[i].astype(np.float32))
            hits += int(g is not None and lab[g[0], g[1], g[2]] == 1)
        geo[t] = hits / max(scored, 1)
    final["Geometric (farthest from hand)"] = geo
    result = {"final": final, "models": models, "tests": [str(t) for t in test_dirs]}
    _write_json(out / "table3.json", result)
    names = [t.name for t in test_dirs]
    (out / "table3.md").write_text("\n".join(["# fed-compare: grasp-point success (Table III)", "",
                                              *_table(final, names), ""]))
    return result


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, help="report folder")
    p.add_argument("--tests", default="", help="comma-separated test folders (default the four generated sets)")


def _tests(a: argparse.Namespace) -> list[str] | None:
    return [x for x in a.tests.split(",") if x] or None


def main_fed_train(argv: Sequence[str] | None = None, prog: str = "handoverkit experiment fed-train") -> int:
    t = argparse.ArgumentParser(prog=prog, description="Fig. 4: FedAvg schedules, centralised, six fine-tuning orders, "
                                                       "depth-only, scored per round on the test sets")
    t.add_argument("--rounds", type=int, default=4, help="FL rounds of the first schedule (seed 10)")
    t.add_argument("--epochs", type=int, default=1, help="local epochs of the first schedule (seed 5)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--sites", default="", help="comma-separated client site folders (default office, medbed, multiview)")
    _common(t)
    a = t.parse_args(argv)
    r = fed_train(out=a.out, rounds=a.rounds, epochs=a.epochs, seed=a.seed, tests=_tests(a),
                  sites=[x for x in a.sites.split(",") if x] or None)
    print(_fed_train_report(r))
    return 0


def main_fed_compare(argv: Sequence[str] | None = None, prog: str = "handoverkit experiment fed-compare") -> int:
    c = argparse.ArgumentParser(prog=prog, description="Table III: trained models and the geometric baseline")
    c.add_argument("--model", action="append", default=[], metavar="NAME=REF",
                   help="a method and its weights (a .pt or a shipped name); default the shipped fed-hanet(-depth)")
    _common(c)
    a = c.parse_args(argv)
    pairs = [m.split("=", 1) for m in a.model]
    if any(len(p) != 2 for p in pairs):
        raise ConfigError("--model takes NAME=REF (REF a .pt path or a shipped name)")
    r = fed_compare(out=a.out, models=dict(pairs) or None, tests=_tests(a))
    print("\n".join(_table(r["final"], [Path(x).name for x in r["tests"]])))
    return 0


register_offline_experiment(OfflineExperiment(
    "fed-train", "parallel-jaw seed, Fig. 4: FedAvg schedules, centralised, fine-tuning orders, depth-only", main_fed_train))
register_offline_experiment(OfflineExperiment(
    "fed-compare", "parallel-jaw seed, Table III: trained HANets and a geometric baseline per test set", main_fed_compare))
