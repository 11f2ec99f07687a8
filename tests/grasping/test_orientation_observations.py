"""Observations as registration leaves them: a 3 x 3 with scale or a little shear is projected to
the nearest rotation exactly as scipy's `Rotation.from_matrix` does, its singular values reported;
only degenerate ones are refused, naming the file. And the seed's median against the mean."""
import math

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import matrix_to_quat, quat_to_matrix, rotation_angle_rad
from handoverkit.grasping.orientation import class_orientation, mean_quaternion, median_quaternion
from handoverkit.grasping.orientation_data import learn_orientations, nearest_rotation, read_observation


def _deg(qa, qb) -> float:
    return math.degrees(rotation_angle_rad(quat_to_matrix(np.asarray(qa)), quat_to_matrix(np.asarray(qb))))


def _random_rotations(n: int, seed: int) -> np.ndarray:
    return Rotation.random(n, random_state=seed).as_matrix()


def _distorted(R: np.ndarray, rng: np.random.Generator, kind: str) -> np.ndarray:
    """R as a registration might return it: scaled (uniformly, or per axis up to 1.7) or sheared."""
    if kind == "uniform":
        return rng.uniform(1.0, 1.7) * R
    if kind == "per-axis":
        return R @ np.diag(rng.uniform(1.0, 1.7, size=3))
    shear = np.eye(3)
    shear[0, 1], shear[1, 2], shear[0, 2] = rng.uniform(-0.15, 0.15, size=3)
    return rng.uniform(1.0, 1.5) * R @ shear


def _save(path, M, t=(0.4, 0.1, 1.0)):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = M, t
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as fh:  # np.save on a name would add ".npy" to the authors' "transformation.npy7"
        np.save(fh, T)
    return path


@pytest.mark.parametrize("kind", ["uniform", "per-axis", "shear"])
def test_a_scaled_or_sheared_transform_is_projected_as_scipy_does(tmp_path, kind):
    rng = np.random.default_rng(7)
    for k, R in enumerate(_random_rotations(40, seed=3)):
        M = _distorted(R, rng, kind)
        obs = read_observation(_save(tmp_path / f"{kind}_{k}.npy", M))
        assert np.allclose(obs.R_giver_object, Rotation.from_matrix(M).as_matrix(), atol=1e-9)
        assert np.allclose(obs.R_giver_object.T @ obs.R_giver_object, np.eye(3), atol=1e-12)
        assert np.allclose(obs.singular_values, np.linalg.svd(M, compute_uv=False), atol=1e-12)
        assert obs.off_rotation == pytest.approx(np.abs(np.linalg.svd(M, compute_uv=False) - 1).max())
        if kind != "shear":  # scale alone leaves the rotation itself
            assert np.allclose(obs.R_giver_object, R, atol=1e-9)


@pytest.mark.parametrize("name,M,why", [
    ("flat.npy", np.diag([1.0, 1.3, 0.0]), "rank-deficient"),
    ("nearly-flat.npy", np.diag([1.0, 1.0, 1e-9]), "rank-deficient"),
    ("line.npy", np.outer([1.0, 0, 0], [0.3, 0.4, 0.5]), "rank-deficient"),
    ("zeros.npy", np.zeros((3, 3)), "all zeros"),
    ("mirror.npy", 1.4 * np.diag([1.0, -1.0, 1.0]), "reflection"),
    ("turned-mirror.npy", -_random_rotations(1, seed=1)[0], "reflection"),
])
def test_a_degenerate_transform_is_refused_naming_the_file(tmp_path, name, M, why):
    path = _save(tmp_path / "cup" / name, M)
    with pytest.raises(ConfigError, match=why) as err:
        read_observation(path)
    assert str(path) in str(err.value) and "accepted: a rotation" in str(err.value) and "\n" not in str(err.value)
    _save(tmp_path / "cup" / "good.npy", np.eye(3))
    with pytest.raises(ConfigError, match=name):  # the whole folder fails on the one file
        learn_orientations(tmp_path, restarts=1)


def test_huge_and_tiny_scales_keep_the_rotation():
    R = _random_rotations(1, seed=5)[0]
    for scale in (1e-200, 1e-3, 1e150):
        Rn, s = nearest_rotation(scale * R)
        assert np.allclose(Rn, R, atol=1e-9) and np.allclose(s, scale, rtol=1e-9)
    with pytest.raises(ConfigError, match="overflows"):
        nearest_rotation(1.5e308 * np.array([[1.0, 1.0, 0.0], [-1.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))  # s = 2.1e308


def _around(q0, degs, rng):
    out = []
    for d in degs:
        axis = rng.normal(size=3)
        turn = Rotation.from_rotvec(math.radians(d) * axis / np.linalg.norm(axis)).as_matrix()
        out.append(matrix_to_quat(turn @ quat_to_matrix(q0)))
    return np.array(out)


def test_the_median_resists_an_outlier_that_drags_the_mean():
    rng = np.random.default_rng(0)
    q0 = matrix_to_quat(_random_rotations(1, seed=2)[0])
    # Nine handovers within 3 deg of q0, and two givers who turned the object by 150 deg.
    inliers = _around(q0, rng.uniform(0, 3, size=9), rng)
    axis = np.array([0.0, 1.0, 0.0])
    odd = matrix_to_quat(Rotation.from_rotvec(math.radians(150) * axis).as_matrix() @ quat_to_matrix(q0))
    quats = np.vstack([inliers, odd, odd])
    median, mean = median_quaternion(quats, restarts=20), mean_quaternion(quats)
    assert _deg(median, q0) < 2.0
    assert _deg(mean, q0) > 5.0  # 7.5 deg: two in eleven pull the least-squares mean that far
    assert np.allclose(class_orientation(quats, "median", restarts=20), median) and np.allclose(class_orientation(quats, "mean"), mean)
    with pytest.raises(ConfigError, match="unknown orientation method 'average'; accepted: median, mean"):
        class_orientation(quats, "average")


def _authors_median(matrices: list[np.ndarray], seed: int) -> np.ndarray:
    """The seed's authors' procedure as their paper and analysis code describe it (written here, not
    copied): scipy's from_matrix to x, y, z, w; 50 starts drawn uniformly in [-1, 1]^4 and
    normalised; scipy's Nelder-Mead with its default options; the least sum of distances kept."""
    obs = np.array([Rotation.from_matrix(M).as_quat() for M in matrices])

    def total(q):
        return float(np.minimum(np.linalg.norm(obs - q, axis=1), np.linalg.norm(obs + q, axis=1)).sum())

    rng = np.random.default_rng(seed)
    best, best_f = None, math.inf
    for _ in range(50):
        x0 = rng.uniform(-1.0, 1.0, size=4)
        x = minimize(total, x0 / np.linalg.norm(x0), method="Nelder-Mead").x
        x = x / np.linalg.norm(x)
        if total(x) < best_f:
            best, best_f = x, total(x)
    x, y, z, w = best
    return np.array([w, x, y, z])


def test_learned_classes_within_5_deg_of_the_authors_median_on_scaled_observations(tmp_path):
    rng = np.random.default_rng(11)
    centres = {"mallet": _random_rotations(1, seed=20)[0], "mug": _random_rotations(1, seed=21)[0]}
    matrices = {}
    for name, R0 in centres.items():  # eight givers, as the seed; one of them turned it far
        degs = [*rng.uniform(0, 25, size=7), 120.0]
        quats = _around(matrix_to_quat(R0), degs, rng)
        matrices[name] = [_distorted(quat_to_matrix(q), rng, kind) for q, kind in
                          zip(quats, ["uniform", "per-axis", "shear"] * 3)]
        for k, M in enumerate(matrices[name]):
            _save(tmp_path / name / f"transformation.npy{k}", M)
    doc = learn_orientations(tmp_path, restarts=20)
    assert doc["method"] == "median" and set(doc["observations"]) == {f"{n}/transformation.npy{k}" for n in centres
                                                                       for k in range(8)}
    for name in centres:
        entry = doc["classes"][name]
        assert 0.0 < entry["max_off_rotation"] <= 0.71
        assert _deg(entry["quat_wxyz"], _authors_median(matrices[name], seed=1)) < 5.0, name
