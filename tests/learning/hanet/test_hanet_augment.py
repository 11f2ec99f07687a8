import numpy as np

from handoverkit.learning.hanet.augment import random_roll, roll_sample
from handoverkit.learning.hanet.dataset import IGNORE
from handoverkit.learning.hanet.train import TrainConfig, train_epochs


def _bar_sample(h: int = 41, w: int = 61) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A horizontal bar through the centre, graspable across it (jaws along 90 deg) only."""
    rgb = np.zeros((h, w, 3), np.uint8)
    depth = np.full((h, w), 0.5, np.float16)
    labels = np.zeros((4, h, w), np.uint8)
    rgb[h // 2, w // 2 - 15:w // 2 + 16] = 255
    labels[2, h // 2, w // 2 - 15:w // 2 + 16] = 1
    return rgb, depth, labels


def test_a_45_degree_turn_runs_the_bar_lower_left_to_upper_right_and_relabels_it():
    rgb, depth, labels = _bar_sample()
    r, d, lab = roll_sample(rgb, depth, labels, turns=1, mirror=False)
    v, u = np.nonzero(r[..., 0])
    # counter-clockwise on screen: further right is higher up (smaller v)
    assert np.corrcoef(u, v)[0, 1] < -0.99
    # jaws across the bar now close along 90 + 45 = 135 = -45 deg (map 3), nowhere else
    assert (lab[3] == 1).sum() == len(u) and not (lab[[0, 1, 2]] == 1).any()
    assert np.array_equal(np.argwhere(lab[3] == 1), np.argwhere(r[..., 0] == 255))
    # corners brought in from outside the frame: no depth, no label
    assert d[0, 0] == 0 and lab[:, 0, 0].tolist() == [IGNORE] * 4


def test_a_mirror_swaps_the_diagonal_maps_and_eight_turns_are_the_identity():
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (30, 40, 3), dtype=np.uint8)
    depth = rng.random((30, 40)).astype(np.float16)
    labels = rng.integers(0, 2, (4, 30, 40), dtype=np.uint8)
    r, d, lab = roll_sample(rgb, depth, labels, turns=8, mirror=False)
    assert np.array_equal(r, rgb) and np.array_equal(d, depth) and np.array_equal(lab, labels)
    r, d, lab = roll_sample(rgb, depth, labels, turns=0, mirror=True)
    assert np.array_equal(lab[1], labels[3][:, ::-1]) and np.array_equal(lab[0], labels[0][:, ::-1])
    # a half turn is the exact point reflection and keeps every map's orientation
    r, d, lab = roll_sample(rgb, depth, labels, turns=4, mirror=False)
    assert np.array_equal(lab, labels[:, ::-1, ::-1]) and np.array_equal(d, depth[::-1, ::-1])


def test_a_quarter_turn_swaps_the_horizontal_and_vertical_maps():
    rgb, depth, labels = _bar_sample(41, 41)
    _, _, lab = roll_sample(rgb, depth, labels, turns=2, mirror=False)
    assert (lab[0] == 1).sum() == labels[2].sum() and not (lab[2] == 1).any()


def test_random_roll_keeps_shapes_and_types_and_training_draws_it():
    rng = np.random.default_rng(1)
    rgb, depth, labels = (np.stack([x] * 3) for x in _bar_sample())
    r, d, lab = random_roll(rgb, depth, labels, rng)
    assert r.shape == rgb.shape and d.dtype == np.float16 and lab.dtype == np.uint8
    assert set(np.unique(lab)) <= {0, 1, IGNORE}

    import torch

    from handoverkit.learning.hanet.dataset import SiteData
    from handoverkit.learning.hanet.model import HANetConfig, build_hanet

    data = SiteData(site="bar", rgb=rgb, depth_m=depth, labels=labels)
    losses = []
    for augment in (False, True):
        torch.manual_seed(0)
        model = build_hanet(HANetConfig(backbone="micro"))
        losses.append(train_epochs(model, data, TrainConfig(epochs=1, batch_size=3, augment=augment)))
    assert np.isfinite(losses).all() and losses[0] != losses[1]


def test_the_federated_run_config_carries_the_augmentation_switch():
    import tomllib

    from handoverkit.learning.hanet.federated.task import APP_DIR, RunSettings

    config = tomllib.loads((APP_DIR / "pyproject.toml").read_text())["tool"]["flwr"]["app"]["config"]
    assert RunSettings.from_config(config).augment is False
    assert RunSettings.from_config({**config, "augment": True}).augment is True
