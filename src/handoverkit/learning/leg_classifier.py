"""Training data and training for the leg classifier (perception.leg_model), from simulated scans only.

Each scene is a MuJoCo model with a receiver (sim.receiver), a random room around it (sim.rooms:
tables, chairs, walls, door frames, bystanders, bins), walking people whose legs take gait poses
(capsules and ellipsoids 4-9 cm in radius, one leg ahead of the other), and loose clutter (boxes,
posts, pillars). Several scanners (sim.laser) look at it from jittered poses with the resolutions of
common leg-tracking lidars (0.25-0.5 deg), 0.5-3 cm range noise, and what such scanners add on top:
beams without a return, and mixed pixels at depth edges (a range between the foreground and the
background). A segment is a leg when at least 70 % of its beams hit the legs of one person: legs
standing close together make one segment, and that segment is where the person is (the leg_tracker
project's labels mark such merged clusters as a leg too).

The model is gradient-boosted trees (logistic loss, histogram splits), in numpy: small enough to
ship as JSON, fast enough to train on one core in minutes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.core.scan import LaserScan
from handoverkit.perception.leg_features import FEATURE_NAMES, SegmentConfig, scan_segments_features
from handoverkit.perception.leg_model import FORMAT
from handoverkit.sim.laser import LaserScannerConfig, SimLaserScanner
from handoverkit.sim.receiver import ReceiverConfig, add_receiver
from handoverkit.sim.rooms import KINDS, SCANNER_XY_M, RoomConfig, add_room, random_room

LEG_SHARE = 0.7  # share of a segment's beams on one leg geom that makes it a leg


@dataclass(frozen=True, kw_only=True)
class SimScanConfig:
    scans_per_scene: int = 4
    step_deg: tuple[float, ...] = (0.25, 0.33, 0.35, 0.36, 0.5)
    noise_sigma_m: tuple[float, float] = (0.005, 0.03)
    dropout: tuple[float, float] = (0.0, 0.04)  # share of beams without a return
    mixed_pixel: tuple[float, float] = (0.0, 0.6)  # chance that an edge beam reads between fore- and background
    height_m: tuple[float, float] = (0.2, 0.45)
    footprint_m: tuple[float, float] = (0.005, 0.03)  # beam footprint width near the scanner (divergence)


def _walker(spec: mujoco.MjSpec, rng: np.random.Generator, name: str, xy: NDArray[np.float64]) -> None:
    """Two legs in a random gait phase: up to 0.4 m apart along the walking direction."""
    yaw = rng.uniform(-math.pi, math.pi)
    body = spec.worldbody.add_body(name=name, pos=[float(xy[0]), float(xy[1]), 0.0],
                                   quat=[math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
    r = rng.uniform(0.04, 0.09)
    half = rng.uniform(0.04, 0.14)
    stride = rng.uniform(-0.4, 0.4)
    for side, sign in (("leg_left", 1.0), ("leg_right", -1.0)):
        x, y = sign * stride / 2, sign * half
        if rng.random() < 0.5:
            body.add_geom(name=f"{name}/{side}", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[r * rng.uniform(0.85, 1.15), 0, 0],
                          fromto=[x, y, 0.08, x, y, 0.9], group=0)
        else:  # trousers seen from the side are wider than from the front
            body.add_geom(name=f"{name}/{side}", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, pos=[x, y, 0.5],
                          size=[r * rng.uniform(1.0, 1.4), r * rng.uniform(0.75, 1.0), 0.6], group=0)


def _clutter(spec: mujoco.MjSpec, rng: np.random.Generator, name: str, xy: NDArray[np.float64]) -> None:
    yaw = rng.uniform(-math.pi, math.pi)
    body = spec.worldbody.add_body(name=name, pos=[float(xy[0]), float(xy[1]), 0.0],
                                   quat=[math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
    kind = rng.integers(3)
    if kind == 0:  # cabinets, boxes, furniture sides
        body.add_geom(name=f"{name}/box", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0, 0, 0.4],
                      size=[rng.uniform(0.05, 0.6), rng.uniform(0.03, 0.4), 0.4], group=0)
    elif kind == 1:  # posts and stands, thinner than legs
        body.add_geom(name=f"{name}/post", type=mujoco.mjtGeom.mjGEOM_CYLINDER, pos=[0, 0, 0.5],
                      size=[rng.uniform(0.008, 0.03), 0.5, 0], group=0)
    else:  # pillars and bins, rounder than legs are flat
        body.add_geom(name=f"{name}/pillar", type=mujoco.mjtGeom.mjGEOM_CYLINDER, pos=[0, 0, 0.5],
                      size=[rng.uniform(0.12, 0.35), 0.5, 0], group=0)


def _scene(rng: np.random.Generator) -> tuple[mujoco.MjModel, NDArray[np.intp]]:
    """A compiled scene and, per geom, the person whose leg it is (-1: not a leg)."""
    spec = mujoco.MjSpec()
    s = np.array(SCANNER_XY_M)
    phi = rng.uniform(-1.2, 1.2)
    # Half the receivers stand within a metre: where a handover happens and legs crowd the view.
    rho = rng.uniform(0.3, 1.2) if rng.random() < 0.5 else rng.uniform(1.2, 4.5)
    p = s + rho * np.array([math.cos(phi), math.sin(phi)])
    receiver = ReceiverConfig(position_m=(float(p[0]), float(p[1])), yaw_rad=rng.uniform(-math.pi, math.pi),
                              height_m=rng.uniform(1.5, 1.95))
    add_receiver(spec, receiver)
    kinds = [k for k in KINDS if rng.random() < 0.5]
    if float(np.linalg.norm(p - s)) > 1.7:  # random_room puts bystanders within 2.4 m, behind the receiver
        kinds = [k for k in kinds if k != "person"]
    try:
        room = random_room(rng, receiver, kinds)
    except ConfigError:
        room = RoomConfig()
    add_room(spec, room)
    taken = [p]

    def free(min_d: float, lo: float, hi: float) -> NDArray[np.float64] | None:
        for _ in range(20):
            b = rng.uniform(-2.0, 2.0)
            q = s + rng.uniform(lo, hi) * np.array([math.cos(b), math.sin(b)])
            if min(float(np.linalg.norm(q - t)) for t in taken) >= min_d:
                taken.append(q)
                return q
        return None

    for k in range(int(rng.integers(0, 4))):
        q = free(0.7, 0.3, 7.0)
        if q is not None:
            _walker(spec, rng, f"walker{k}", q)
    for k in range(int(rng.integers(0, 7))):
        q = free(0.9, 0.5, 7.0)
        if q is not None:
            _clutter(spec, rng, f"clutter{k}", q)
    model = spec.compile()
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(model.ngeom)]
    owners = sorted({n.rsplit("/", 1)[0] for n in names if n.endswith(("/leg_left", "/leg_right"))})
    return model, np.array([owners.index(n.rsplit("/", 1)[0]) if n.endswith(("/leg_left", "/leg_right")) else -1
                            for n in names], dtype=np.intp)


def _sensor_artifacts(r: NDArray[np.float64], step_rad: float, rng: np.random.Generator,
                      c: SimScanConfig) -> NDArray[np.float64]:
    """Mixed pixels (veiling): at a depth edge, the beams on the far side whose footprint still
    touches the edge read between the two ranges, a streak that can join a leg to what stands behind
    it (long at close range, where beams are dense); then beams that return nothing."""
    r = r.copy()
    p_mix = rng.uniform(*c.mixed_pixel)
    footprint_m = rng.uniform(*c.footprint_m)
    fin = np.isfinite(r)
    edges = np.nonzero(fin[:-1] & fin[1:] & (np.abs(np.diff(np.where(fin, r, 0.0))) > 0.1))[0]
    for i in edges:
        if rng.random() >= p_mix:
            continue
        fg, way = (i, 1) if r[i] < r[i + 1] else (i + 1, -1)
        k = int(np.clip(round(footprint_m * rng.uniform(0.3, 1.0) / (r[fg] * step_rad)), 1, 15))
        far = [fg + way * (m + 1) for m in range(k) if 0 <= fg + way * (m + 1) < len(r)]
        for m, b in enumerate(far):
            if np.isfinite(r[b]) and r[b] > r[fg]:
                frac = (m + rng.uniform(0.2, 0.9)) / (len(far) + 1)
                r[b] = r[fg] + frac * (r[b] - r[fg])
    r[rng.random(len(r)) < rng.uniform(*c.dropout)] = np.inf
    return r


def simulated_segments(n_scenes: int, seed: int, config: SimScanConfig = SimScanConfig(),
                       segment: SegmentConfig | None = None) -> tuple[NDArray[np.float64], NDArray[np.int8], NDArray[np.intp]]:
    """Features X, labels y (1 = leg) and the scene index of every segment of `n_scenes` simulated scenes."""
    rng = np.random.default_rng(seed)
    segment = segment or SegmentConfig()
    X, y, scene = [], [], []
    for k in range(n_scenes):
        model, owner = _scene(rng)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        for _ in range(config.scans_per_scene):
            step = float(rng.choice(config.step_deg))
            s = np.array(SCANNER_XY_M) + rng.uniform(-0.3, 0.3, 2)
            cfg = LaserScannerConfig(position_m=(float(s[0]), float(s[1])), yaw_rad=rng.uniform(-0.4, 0.4),
                                     n_beams=int(round(270.0 / step)) + 1, noise_sigma_m=rng.uniform(*config.noise_sigma_m),
                                     height_m=rng.uniform(*config.height_m), range_max_m=float(rng.uniform(8.0, 30.0)))
            scanner = SimLaserScanner(model, cfg)
            scan = scanner.scan(data, rng)
            geom = scanner._geomid.copy()  # which geom each beam hit, from the same cast
            ranges = _sensor_artifacts(np.asarray(scan.ranges_m), math.radians(step), rng, config)
            noisy = LaserScan(angles_rad=scan.angles_rad, ranges_m=ranges, T_world_scanner=scan.T_world_scanner)
            segs, F, _, _ = scan_segments_features(noisy, segment)
            for seg, f in zip(segs, F):
                g = geom[seg.idx]
                who = owner[g[g >= 0]]
                ids, counts = np.unique(who[who >= 0], return_counts=True)
                leg = len(ids) > 0 and counts.max() >= LEG_SHARE * len(seg.idx)
                X.append(f)
                y.append(int(leg))
                scene.append(k)
    return (np.array(X, dtype=float).reshape(-1, len(FEATURE_NAMES)), np.array(y, dtype=np.int8),
            np.array(scene, dtype=np.intp))


def _bin_edges(X: NDArray[np.float64], n_bins: int) -> list[NDArray[np.float64]]:
    qs = np.linspace(0, 1, n_bins + 1)[1:-1]
    return [np.unique(np.quantile(X[:, j], qs)) for j in range(X.shape[1])]


def fit_gbdt(X: NDArray[np.float64], y: NDArray, *, n_trees: int = 150, depth: int = 3, learning_rate: float = 0.15,
             n_bins: int = 32, min_leaf: float = 20.0, l2: float = 1.0, subsample: float = 0.8, seed: int = 0,
             balanced: bool = True) -> dict:
    """Gradient-boosted trees with logistic loss; returns the "handoverkit-leg-gbdt/1" document."""
    rng = np.random.default_rng(seed)
    y = np.asarray(y, dtype=float)
    w = np.ones(len(y))
    if balanced:  # legs are a few percent of all segments
        w = np.where(y > 0, 0.5 / max(y.mean(), 1e-9), 0.5 / max(1 - y.mean(), 1e-9))
    edges = _bin_edges(X, n_bins)
    Xb = np.stack([np.searchsorted(e, X[:, j], side="right") for j, e in enumerate(edges)], axis=1)
    pw = float(np.sum(w * y) / np.sum(w))
    base = math.log(pw / (1 - pw))
    z = np.full(len(y), base)
    trees = []
    for _ in range(n_trees):
        p = 1 / (1 + np.exp(-z))
        g, h = w * (p - y), w * np.maximum(p * (1 - p), 1e-6)
        rows = np.nonzero(rng.random(len(y)) < subsample)[0]
        t: dict[str, list] = {"feature": [], "threshold": [], "left": [], "right": [], "value": []}

        def grow(idx: NDArray[np.intp], d: int, t: dict[str, list] = t, g: NDArray = g, h: NDArray = h) -> int:
            node = len(t["feature"])
            for key in t:
                t[key].append(-1 if key in ("feature", "left", "right") else 0.0)
            G, H = float(g[idx].sum()), float(h[idx].sum())
            best = (0.0, -1, -1)
            if d < depth and len(idx) >= 2 * min_leaf:
                for j in range(X.shape[1]):
                    nb = len(edges[j]) + 1
                    GL = np.cumsum(np.bincount(Xb[idx, j], g[idx], nb))[:-1]
                    HL = np.cumsum(np.bincount(Xb[idx, j], h[idx], nb))[:-1]
                    NL = np.cumsum(np.bincount(Xb[idx, j], None, nb))[:-1]
                    gain = GL ** 2 / (HL + l2) + (G - GL) ** 2 / (H - HL + l2) - G ** 2 / (H + l2)
                    gain[(NL < min_leaf) | (len(idx) - NL < min_leaf)] = -np.inf
                    b = int(np.argmax(gain)) if len(gain) else -1
                    if b >= 0 and gain[b] > best[0]:
                        best = (float(gain[b]), j, b)
            if best[1] < 0:
                t["value"][node] = -learning_rate * G / (H + l2)
                return node
            _, j, b = best
            go_left = Xb[idx, j] <= b
            t["feature"][node], t["threshold"][node] = j, float(edges[j][b])
            t["left"][node] = grow(idx[go_left], d + 1)
            t["right"][node] = grow(idx[~go_left], d + 1)
            return node

        grow(rows, 0)
        trees.append(t)
        z += _predict_tree(t, X)
    return {"format": FORMAT, "features": list(FEATURE_NAMES), "base_score": base, "threshold": 0.5, "trees": trees}


def _predict_tree(t: dict[str, list], X: NDArray[np.float64]) -> NDArray[np.float64]:
    f, thr = np.asarray(t["feature"]), np.asarray(t["threshold"])
    left, right, val = np.asarray(t["left"]), np.asarray(t["right"]), np.asarray(t["value"])
    node = np.zeros(len(X), dtype=np.intp)
    for _ in range(64):
        inner = f[node] >= 0
        if not inner.any():
            break
        n = node[inner]
        node[inner] = np.where(X[np.nonzero(inner)[0], f[n]] < thr[n], left[n], right[n])
    return val[node]


def binary_metrics(y: NDArray, p: NDArray[np.float64], threshold: float) -> dict[str, float]:
    y = np.asarray(y).astype(bool)
    pred = p >= threshold
    tp, fp, fn = int(np.sum(pred & y)), int(np.sum(pred & ~y)), int(np.sum(~pred & y))
    prec = tp / max(tp + fp, 1)
    rec = tp / max(tp + fn, 1)
    return {"precision": prec, "recall": rec, "f1": 2 * prec * rec / max(prec + rec, 1e-12),
            "accuracy": float(np.mean(pred == y)), "positives": int(y.sum()), "n": int(len(y))}


def best_threshold(y: NDArray, p: NDArray[np.float64]) -> float:
    """The probability threshold with the best F1 on (simulated) validation segments."""
    grid = np.linspace(0.2, 0.9, 15)
    return float(max(grid, key=lambda t: binary_metrics(y, p, float(t))["f1"]))


__all__ = ["LEG_SHARE", "SimScanConfig", "best_threshold", "binary_metrics", "fit_gbdt", "simulated_segments"]
