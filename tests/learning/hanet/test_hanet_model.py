"""HANet: shapes, the depth clip, overfitting one sample, save/load with the sidecar."""
import numpy as np
import pytest
import torch

from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.learning.hanet.dataset import load_site
from handoverkit.learning.hanet.model import BACKBONES, HANetConfig, build_hanet, load_hanet, preprocess, save_hanet
from handoverkit.learning.hanet.toy import make_toy_site
from handoverkit.learning.hanet.train import TrainConfig, evaluate, train_epochs


@pytest.mark.parametrize("depth_only", [False, True])
def test_output_is_four_two_class_maps_at_input_size(depth_only):
    model = build_hanet(HANetConfig(backbone="micro", depth_only=depth_only))
    rgb, depth = preprocess(torch.zeros(2, 24, 32, 3, dtype=torch.uint8), torch.full((2, 24, 32), 0.5))
    assert model(rgb, depth).shape == (2, 4, 2, 24, 32)
    assert (model.rgb_trunk is None) == depth_only


def test_light_backbone_runs_at_reduced_resolution():
    model = build_hanet(HANetConfig(backbone="light"))
    rgb, depth = preprocess(torch.zeros(1, 120, 160, 3, dtype=torch.uint8), torch.full((1, 120, 160), 0.5))
    with torch.no_grad():
        assert model(rgb, depth).shape == (1, 4, 2, 120, 160)


def test_resnet101_backbone_has_the_seed_layout():
    spec = BACKBONES["resnet101"]
    assert spec.bottleneck and spec.blocks == (3, 4, 23, 3) and spec.out_channels == 2048


def test_depth_beyond_75_cm_is_one_flat_value_and_missing_stays_zero():
    _, depth = preprocess(torch.zeros(1, 1, 4, 3, dtype=torch.uint8), torch.tensor([[[0.0, 0.5, 0.9, 3.0]]]))
    assert depth.flatten().tolist() == pytest.approx([0.0, 0.5 / 0.75, 1.0, 1.0])


def test_unknown_backbone_lists_the_accepted_ones():
    with pytest.raises(UnknownNameError, match="light.*micro.*resnet101"):
        HANetConfig(backbone="vgg")
    with pytest.raises(ConfigError, match="thetas_deg"):
        HANetConfig(thetas_deg=(0.0, 90.0))


def test_network_overfits_one_sample(tmp_path):
    torch.manual_seed(0)
    data = load_site(make_toy_site(tmp_path / "one", site="one", count=1))
    model = build_hanet(HANetConfig(backbone="micro"))
    before = evaluate(model, data)
    loss = train_epochs(model, data, TrainConfig(epochs=200))
    after = evaluate(model, data)
    assert after.loss < 0.2 < before.loss and loss < 0.2
    assert after.success == 1.0 and after.count == 1


def test_save_and_load_round_trip_with_sidecar(tmp_path):
    model = build_hanet(HANetConfig(backbone="micro", depth_only=True))
    path = save_hanet(tmp_path / "w" / "hanet.pt", model, note="x")
    loaded = load_hanet(path)
    assert loaded.config == model.config
    for a, b in zip(model.state_dict().values(), loaded.state_dict().values()):
        assert torch.equal(a, b)
    assert '"note": "x"' in (tmp_path / "w" / "hanet.pt.json").read_text()
    with pytest.raises(ConfigError, match="sidecar"):
        load_hanet(tmp_path / "missing.pt")


def test_success_proxy_counts_the_top_pixel_on_a_good_label(tmp_path):
    data = load_site(make_toy_site(tmp_path / "s", site="s", count=2))

    class Oracle(torch.nn.Module):  # puts its best score exactly on the first good label of each sample
        config = HANetConfig(backbone="micro")

        def forward(self, rgb, depth):
            n = rgb.shape[0]
            out = torch.zeros(n, 4, 2, 24, 32)
            lab = torch.from_numpy(data.labels[:n].astype(np.int64))
            for i in range(n):
                t, y, x = (lab[i] == 1).nonzero()[0]
                out[i, t, 1, y, x] = 10.0
            return out

    assert evaluate(Oracle(), data).success == 1.0
