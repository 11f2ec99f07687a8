"""The pretrained-encoder affordance trainer: per-set feature caches, resuming, tuned encoder blocks."""
import numpy as np
import pytest

torch = pytest.importorskip("torch")

from handoverkit.core.errors import ConfigError  # noqa: E402
from handoverkit.learning.affordance_crops import CropConfig  # noqa: E402
from handoverkit.learning.train_affordance_lite import TrainLiteConfig, train_lite  # noqa: E402


def _views(n: int, label: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    rgb = rng.integers(0, 255, (n, 96, 128, 3), dtype=np.uint8)
    labels = np.zeros((n, 96, 128), np.uint8)
    labels[:, 30:60, 20:80] = label
    labels[:, 30:60, 80:100] = 1  # a handle
    return rgb, labels


def _config(**kw) -> TrainLiteConfig:
    return TrainLiteConfig(epochs=1, batch_size=2, decoder_channels=8, crops=CropConfig(size_px=64), **kw)


def test_each_set_is_cached_on_its_own_and_reused_until_it_changes(tmp_path):
    a, b = _views(2, 2, 0), _views(2, 6, 1)
    logs: list[str] = []
    train_lite([("a", *a), ("b", *b)], _config(), work_dir=tmp_path, log=logs.append)
    assert sorted(p.name for p in tmp_path.glob("features_*.npz")) == ["features_0_0.npz", "features_1_0.npz"]
    assert sum("through the encoder" in m for m in logs) == 2
    (tmp_path / "checkpoint.pt").unlink()
    logs.clear()
    train_lite([("a", *a), ("c", *_views(3, 5, 2))], _config(), work_dir=tmp_path, log=logs.append)
    encoded = [m for m in logs if "through the encoder" in m]
    assert len(encoded) == 1 and encoded[0].startswith("set c")  # set a's cache kept, b's replaced by c


def test_tuned_blocks_change_and_the_others_stay_as_imagenet_left_them(tmp_path):
    from handoverkit.perception.encoders import build_efficientnet_lite0

    net, history = train_lite([("a", *_views(2, 2, 0))], _config(tune_encoder_blocks=5, encoder_lr_scale=1.0),
                              log=lambda m: None)
    imagenet = build_efficientnet_lite0().state_dict()
    tuned = net.encoder.state_dict()
    assert not torch.equal(tuned["_blocks.15._project_conv.weight"], imagenet["_blocks.15._project_conv.weight"])
    assert torch.equal(tuned["_blocks.10._project_conv.weight"], imagenet["_blocks.10._project_conv.weight"])
    assert torch.equal(tuned["_blocks.15._bn2.running_var"], imagenet["_blocks.15._bn2.running_var"])
    assert len(history) == 1 and np.isfinite(history[0]["train_loss"])


def test_only_cached_levels_can_start_the_tuned_blocks():
    with pytest.raises(ConfigError, match="tune_encoder_blocks"):
        TrainLiteConfig(tune_encoder_blocks=4)


def test_a_warm_start_begins_from_the_saved_decoder_and_refuses_one_that_does_not_fit(tmp_path):
    from handoverkit.learning.affordance_model import save_affordance_net
    from handoverkit.perception.affordance_segmenter import AffordanceNetConfig

    net, _ = train_lite([("a", *_views(2, 2, 0))], _config(), log=lambda m: None)
    saved, _ = save_affordance_net(net, AffordanceNetConfig(encoder="efficientnet-lite0", decoder_channels=8,
                                                            input_width_px=64, input_height_px=64), tmp_path / "a.pt", {})
    logs: list[str] = []
    warm, _ = train_lite([("a", *_views(2, 2, 0))], _config(init=str(saved), learning_rate=1e-9), log=logs.append)
    assert any("decoder started from" in m for m in logs)
    name = next(k for k in net.state_dict() if not k.startswith("encoder.") and k.endswith("weight"))
    assert torch.allclose(warm.state_dict()[name], net.state_dict()[name].half().float(), atol=1e-3)
    with pytest.raises(ConfigError, match="do not fit"):
        train_lite([("a", *_views(2, 2, 0))], TrainLiteConfig(epochs=1, batch_size=2, decoder_channels=16,
                                                                crops=CropConfig(size_px=64), init=str(saved)),
                   log=lambda m: None)
    with pytest.raises(ConfigError, match="no such file"):
        train_lite([("a", *_views(2, 2, 0))], _config(init=str(tmp_path / "none.pt")), log=lambda m: None)
