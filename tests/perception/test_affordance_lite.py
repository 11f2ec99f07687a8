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
