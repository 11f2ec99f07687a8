"""The pretrained-encoder affordance net: shapes, saving only what training changed, loading it back."""
import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from handoverkit.core.errors import ConfigError  # noqa: E402
from handoverkit.learning.affordance_model import save_affordance_net  # noqa: E402
from handoverkit.perception.affordance_segmenter import (  # noqa: E402
    AffordanceNetConfig,
    AffordanceSegmenter,
    AffordanceWeightsError,
    build_affordance_net,
)

LITE = AffordanceNetConfig(encoder="efficientnet-lite0", decoder_channels=16, input_width_px=64, input_height_px=64)


def test_config_refuses_depth_and_sizes_the_encoder_cannot_take():
    with pytest.raises(ConfigError, match="multiples of 32"):
        AffordanceNetConfig(encoder="efficientnet-lite0", input_width_px=100, input_height_px=64)
    with pytest.raises(ConfigError, match="RGB only"):
        AffordanceNetConfig(encoder="efficientnet-lite0", input_width_px=64, input_height_px=64, depth_input=True)
    with pytest.raises(ConfigError, match="encoder must be one of"):
        AffordanceNetConfig(encoder="resnet")


def test_saved_file_holds_the_decoder_only_and_loads_into_a_segmenter(tmp_path):
    net = build_affordance_net(LITE)
    with torch.no_grad():
        net.head.bias.copy_(torch.tensor([0, 0, 0, 0, 5.0, 0, 0, 0]))  # every pixel "contain"
    path, _ = save_affordance_net(net, LITE, tmp_path / "lite.pt", {})
    state = torch.load(path, weights_only=True)
    assert state and not any(k.startswith("encoder.") for k in state)
    assert json.loads(path.with_suffix(".json").read_text())["net"]["encoder"] == "efficientnet-lite0"
    seg = AffordanceSegmenter(path)
    labels = seg.segment(np.random.default_rng(0).integers(0, 255, (75, 50, 3), dtype=np.uint8))
    assert labels.shape == (75, 50) and set(np.unique(labels)) == {4}
    assert seg.input_size(50, 75) == (32 * round(64 * 50 / 75 / 32), 64)  # longer side at the input size


def test_a_file_missing_decoder_tensors_is_refused(tmp_path):
    net = build_affordance_net(LITE)
    path, _ = save_affordance_net(net, LITE, tmp_path / "lite.pt", {})
    state = torch.load(path, weights_only=True)
    state.pop(next(iter(state)))
    torch.save(state, path)
    with pytest.raises(AffordanceWeightsError, match="cannot be loaded"):
        AffordanceSegmenter(path)


def test_the_context_branch_is_saved_and_loaded_with_its_setting(tmp_path):
    config = AffordanceNetConfig(encoder="efficientnet-lite0", decoder_channels=16, context=True, input_width_px=64,
                                 input_height_px=64)
    net = build_affordance_net(config)
    path, _ = save_affordance_net(net, config, tmp_path / "ctx.pt", {})
    assert any(k.startswith("context.") for k in torch.load(path, weights_only=True))
    seg = AffordanceSegmenter(path)
    assert seg.config.context and seg.segment(np.zeros((40, 40, 3), np.uint8)).shape == (40, 40)


def test_tuned_encoder_blocks_are_saved_and_loaded_back_the_rest_comes_from_the_wheel(tmp_path):
    config = AffordanceNetConfig(encoder="efficientnet-lite0", decoder_channels=16, tuned_encoder_blocks=5,
                                 input_width_px=64, input_height_px=64)
    net = build_affordance_net(config)
    with torch.no_grad():
        net.encoder._blocks[15]._project_conv.weight.mul_(0.5)
    path, _ = save_affordance_net(net, config, tmp_path / "tuned.pt", {})
    state = torch.load(path, weights_only=True)
    tuned = {int(k.split(".")[2]) for k in state if k.startswith("encoder.")}
    assert tuned == {11, 12, 13, 14, 15}
    seg = AffordanceSegmenter(path)
    fresh = build_affordance_net(config)
    for k, v in seg.net.state_dict().items():
        expected = net.state_dict()[k] if k in state else fresh.state_dict()[k]
        assert torch.allclose(v.float(), expected.float(), atol=2e-3 * (1 + expected.float().abs().max())), k
    with pytest.raises(ConfigError, match="tuned_encoder_blocks"):
        AffordanceNetConfig(encoder="efficientnet-lite0", tuned_encoder_blocks=3, input_width_px=64, input_height_px=64)


def test_mirror_averaging_makes_the_labels_of_a_mirrored_image_the_mirrored_labels(tmp_path):
    torch.manual_seed(0)
    net = build_affordance_net(LITE)
    with torch.no_grad():
        for p in net.head.parameters():
            p.normal_(0, 1.0)
    path, _ = save_affordance_net(net, LITE, tmp_path / "lite.pt", {})
    rgb = np.random.default_rng(1).integers(0, 255, (64, 64, 3), dtype=np.uint8)  # the net's input size
    plain, mirrored = AffordanceSegmenter(path, mirror=False), AffordanceSegmenter(path)
    assert len(np.unique(plain.segment(rgb))) > 1
    assert not np.array_equal(plain.segment(rgb[:, ::-1])[:, ::-1], plain.segment(rgb))  # the net alone is not symmetric
    np.testing.assert_array_equal(mirrored.segment(rgb[:, ::-1])[:, ::-1], mirrored.segment(rgb))
