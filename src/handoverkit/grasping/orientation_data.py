"""Observed handover orientations on disk, their per-class orientations, and a generator of plausible ones.

Observations (the affordance seed's annotated human-to-human handovers, 000, III-A-1):

    OBS_DIR/<class>/<any name>   one NumPy .npy file each (np.save of a 4 x 4 float array): the
                                 object's homogeneous transform T_giver_object in the giver's frame
                                 (x towards the receiver, z up). Any file name, e.g. the seed's
                                 authors' `transformation.npy104`; names starting with '.' are
                                 skipped. <class> is one of the 12 robot-to-human categories
                                 (core.affordance.R2H_CATEGORIES).

The upper-left 3 x 3 may carry scale or a little shear, as a registration or a fitted box leaves
it (the seed's authors' files have singular values up to about 1.7): the rotation taken is the
nearest one, R = U V^T of its SVD U S V^T (the orthogonal Procrustes solution, what scipy's
`Rotation.from_matrix` computes since the fix of scipy issue 22417 in 2025; older releases
used Markley's formula, which is exact only for rotations), and each file's singular values are reported.
Refused, naming the file: a reflection or a collapse (det <= 0, rank below 3), non-finite values,
a bottom row other than [0, 0, 0, 1].

The learned file (`ObservationOrientation.from_file` reads it), JSON:

    {"format": "handoverkit-orientations/1", "method": "median" | "mean",
     "classes": {"<class>": {"quat_xyzw": [x, y, z, w], "quat_wxyz": [w, x, y, z],
                             "n_observations": n, "affordances": [UMD ids of the class],
                             "max_off_rotation": max over its files of max |s - 1|}},
     "observations": {"<class>/<file>": {"singular_values": [s1, s2, s3], "off_rotation": max |s - 1|}}}

The affordances come from `CATEGORY_AFFORDANCES`: they make the one-hot the 1-NN looks up.

    handoverkit orientation generate OBS_DIR --per-class 20 --seed 0
    handoverkit orientation learn OBS_DIR --out src/handoverkit/grasping/data/orientations.json

made the shipped `grasping/data/orientations.json` from generated observations (no human
recordings exist here): per class, the rule orientation turned by a fixed per-class habit
(`HABITS_DEG`, within 20 deg) and then by human-like noise.
"""
from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import R2H_CATEGORIES
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import euler_xyz_to_quat, matrix_to_quat, quat_multiply, quat_to_matrix
from handoverkit.grasping.orientation import (
    CATEGORY_AFFORDANCES,
    DEFAULT_METHOD,
    ORIENTATIONS_FORMAT,
    class_orientation,
    rule_orientation,
)

BOTTOM_ROW_TOL = 1e-3
# Singular values below this fraction of the largest: the 3 x 3 has collapsed a direction (rank < 3).
RANK_TOL = 1e-6
# A giver's habit per class, on top of the rule (extrinsic roll, pitch, yaw in the giver frame, deg):
# tools a little handle-down and turned to the giver's right hand, a knife's edge turned away, a
# bowl a little tilted towards the receiver. All within 20 deg, so every mean satisfies the rule.
HABITS_DEG: dict[str, tuple[float, float, float]] = {
    "bottle": (0.0, 5.0, 0.0), "bowl": (0.0, 8.0, 0.0), "cup": (0.0, 5.0, 0.0), "hammer": (0.0, -10.0, 12.0),
    "knife": (15.0, -5.0, 10.0), "ladle": (0.0, -12.0, 8.0), "mallet": (0.0, -10.0, 15.0), "mug": (0.0, 0.0, -15.0),
    "scissors": (0.0, -5.0, 10.0), "scoop": (0.0, -8.0, 5.0), "spatula": (-10.0, -10.0, 8.0), "spoon": (0.0, -8.0, 12.0),
}


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


@dataclass(frozen=True, kw_only=True)
class Observation:
    """One observation file: the nearest rotation to its 3 x 3 and how far that 3 x 3 was from one."""

    path: Path
    R_giver_object: NDArray[np.float64]  # 3 x 3, the nearest rotation (polar factor)
    singular_values: tuple[float, float, float]  # of the file's 3 x 3, largest first; all 1 for a rotation

    @property
    def off_rotation(self) -> float:
        """max |s - 1| over the singular values: 0 for a rotation, 0.7 for a uniform scale of 1.7."""
        return max(abs(v - 1.0) for v in self.singular_values)


def nearest_rotation(M: NDArray, source: str = "matrix") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R, singular values) of a 3 x 3 with det > 0 and full rank: R = U V^T from M = U S V^T, the
    rotation nearest M in the Frobenius norm; ConfigError naming `source` for a degenerate M."""
    M = np.asarray(M, dtype=np.float64)
    if M.shape != (3, 3) or not np.all(np.isfinite(M)):
        raise ConfigError(f"{source}: need a finite 3 x 3, got shape {M.shape}")
    # Divided by its largest entry first: R does not change, and huge or tiny entries cannot
    # overflow the SVD or the determinant.
    scale = float(np.abs(M).max())
    accepted = "accepted: a rotation, possibly with scale or small shear (det > 0, rank 3)"
    if scale == 0.0:
        raise ConfigError(f"{source}: the upper-left 3 x 3 is all zeros; {accepted}")
    U, s, Vt = np.linalg.svd(M / scale)
    det = float(np.linalg.det(M / scale))
    if s[-1] <= RANK_TOL * s[0]:
        raise ConfigError(f"{source}: the upper-left 3 x 3 is rank-deficient (singular values "
                          f"{', '.join(f'{v * scale:.4g}' for v in s)}); {accepted}")
    with np.errstate(over="ignore"):  # reported only: inf says how huge
        values, det_m = s * scale, det * np.float64(scale) ** 3
    if det <= 0:
        raise ConfigError(f"{source}: the upper-left 3 x 3 is a reflection, not a rotation (det = {det_m:.4g}); {accepted}")
    if not np.all(np.isfinite(values)):
        raise ConfigError(f"{source}: the upper-left 3 x 3 overflows (singular values beyond 1e308); {accepted}")
    R: NDArray[np.float64] = U @ Vt  # det(U V^T) = sign(det M) = +1: no reflection to undo
    return R, values


def read_observation(path: str | Path) -> Observation:
    """One observation file's nearest rotation and singular values; ConfigError naming the file otherwise."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            value = np.load(fh, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise ConfigError(f"{path}: not a readable NumPy .npy file ({_one_line(exc)})") from None
    if not isinstance(value, np.ndarray):  # an .npz archive loads as a mapping of arrays
        raise ConfigError(f"{path}: an .npz archive, not one .npy array (save the 4 x 4 transform with np.save)")
    if value.shape != (4, 4):
        raise ConfigError(f"{path}: a {value.shape} array; accepted: a 4 x 4 homogeneous transform")
    if not np.issubdtype(value.dtype, np.number) or np.iscomplexobj(value):
        raise ConfigError(f"{path}: a {value.dtype} array; accepted: real numbers")
    T = value.astype(np.float64)
    if not np.all(np.isfinite(T)):
        raise ConfigError(f"{path}: holds non-finite values (NaN or inf)")
    if np.abs(T[3] - [0.0, 0.0, 0.0, 1.0]).max() > BOTTOM_ROW_TOL:
        raise ConfigError(f"{path}: bottom row is {[float(f'{v:.4g}') for v in T[3]]}; accepted: [0, 0, 0, 1]")
    R, s = nearest_rotation(T[:3, :3], str(path))
    return Observation(path=path, R_giver_object=R, singular_values=(float(s[0]), float(s[1]), float(s[2])))


def _class_files(obs_dir: Path) -> dict[str, list[Path]]:
    if not obs_dir.is_dir():
        raise ConfigError(f"{obs_dir}: no such folder of observations (OBS_DIR/<class>/<files>)")
    folders = sorted(p for p in obs_dir.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not folders:
        raise ConfigError(f"{obs_dir}: no class folders; accepted: folders named after the categories "
                          f"{', '.join(R2H_CATEGORIES)}, each holding .npy observations")
    out: dict[str, list[Path]] = {}
    for folder in folders:
        if folder.name not in CATEGORY_AFFORDANCES:
            raise ConfigError(f"{folder}: unknown class {folder.name!r}; accepted: {', '.join(R2H_CATEGORIES)}")
        files = sorted(p for p in folder.iterdir() if p.is_file() and not p.name.startswith("."))
        if not files:
            raise ConfigError(f"{folder}: an empty class folder; it needs at least one .npy observation")
        out[folder.name] = files
    return out


def learn_orientations(obs_dir: str | Path, *, method: str = DEFAULT_METHOD, restarts: int = 50,
                       seed: int = 0) -> dict:
    """The orientation document (see the module docstring) of the observations under `obs_dir`."""
    class_orientation(np.array([[1.0, 0, 0, 0]]), method, restarts=1)  # an unknown method fails before any file is read
    obs_dir = Path(obs_dir)
    # Every file is checked before any class is computed: a bad file fails at once.
    observed = {name: [read_observation(f) for f in files] for name, files in _class_files(obs_dir).items()}
    classes, per_file = {}, {}
    for name, obs in observed.items():
        q = class_orientation(np.array([matrix_to_quat(o.R_giver_object) for o in obs]), method,
                              restarts=restarts, seed=seed)
        classes[name] = {"quat_xyzw": [float(v) for v in (*q[1:], q[0])], "quat_wxyz": [float(v) for v in q],
                         "n_observations": len(obs), "affordances": sorted(CATEGORY_AFFORDANCES[name]),
                         "max_off_rotation": round(max(o.off_rotation for o in obs), 6)}
        for o in obs:
            per_file[f"{name}/{o.path.name}"] = {"singular_values": [round(v, 6) for v in o.singular_values],
                                                 "off_rotation": round(o.off_rotation, 6)}
    return {"format": ORIENTATIONS_FORMAT, "method": method, "classes": classes, "observations": per_file}


def save_orientations(doc: dict, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # One line per class: the file reads as a table and diffs per class.
    def table(key: str) -> str:
        rows = ",\n".join(f"    {json.dumps(k)}: {json.dumps(v)}" for k, v in doc.get(key, {}).items())
        return f'  "{key}": {{\n{rows}\n  }}'

    head = "".join(f'  "{k}": {json.dumps(doc[k])},\n' for k in ("format", "method") if k in doc)
    tables = ",\n".join(table(k) for k in ("classes", "observations") if k in doc)
    path.write_text(f"{{\n{head}{tables}\n}}\n")
    return path


def nominal_orientation(category: str) -> NDArray[np.float64]:
    """The generator's mean for `category`: the rule orientation turned by the class's habit (w, x, y, z)."""
    if category not in HABITS_DEG:
        raise ConfigError(f"unknown category {category!r}; accepted: {', '.join(R2H_CATEGORIES)}")
    roll, pitch, yaw = (math.radians(a) for a in HABITS_DEG[category])
    q = quat_multiply(euler_xyz_to_quat(roll, pitch, yaw), rule_orientation(CATEGORY_AFFORDANCES[category]))
    return q if q[0] >= 0 else -q


def _exp_rotation(v: NDArray) -> NDArray[np.float64]:
    angle = float(np.linalg.norm(v))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * v / angle])


def generate_observations(out_dir: str | Path, per_class: int = 20, seed: int = 0, *,
                          classes: Iterable[str] = R2H_CATEGORIES, noise_deg: float = 10.0,
                          yaw_spread_deg: float = 15.0) -> dict[str, NDArray[np.float64]]:
    """Write `per_class` observation files per class (OUT_DIR/<class>/obs_NNN.npy): the nominal
    orientation turned by a random rotation in the giver frame with standard deviations
    `noise_deg` about x and y and `yaw_spread_deg` about z, at a handover point near (0.5, 0, 1.0) m.
    Returns each class's nominal (the known mean)."""
    if per_class < 1 or noise_deg < 0 or yaw_spread_deg < 0:
        raise ConfigError(f"per_class must be >= 1 and the noise non-negative, got {per_class}, {noise_deg}, {yaw_spread_deg}")
    rng = np.random.default_rng(seed)
    sigma = np.radians([noise_deg, noise_deg, yaw_spread_deg])
    out, means = Path(out_dir), {}
    for name in classes:
        q0 = nominal_orientation(name)
        folder = out / name
        folder.mkdir(parents=True, exist_ok=True)
        for k in range(per_class):
            T = np.eye(4)
            T[:3, :3] = quat_to_matrix(quat_multiply(_exp_rotation(rng.normal(size=3) * sigma), q0))
            T[:3, 3] = np.array([0.5, 0.0, 1.0]) + rng.normal(scale=0.03, size=3)
            np.save(folder / f"obs_{k:03d}.npy", T)
        means[name] = q0
    return means


__all__ = ["BOTTOM_ROW_TOL", "HABITS_DEG", "RANK_TOL", "Observation", "generate_observations", "learn_orientations",
           "nearest_rotation", "nominal_orientation", "read_observation", "save_orientations"]
