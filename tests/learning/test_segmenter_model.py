"""The segmentation network, its metrics and its saved form."""
import numpy as np
import pytest

torch = pytest.importorskip("torch")

from handoverkit.learning.segmenter_model import (  # noqa: E402
    SegmenterNetConfig,
    build_segmenter_net,
    class_weights,
    confusion_matrix,
    count_parameters,
    iou_per_class,
    rgb_to_input,
    save_segmenter,
)
from handoverkit.learning.train_segmenter import TrainSegmenterConfig, split_by_scene, train_segmenter  # noqa: E402
from handoverkit.perception.segmenter import LearnedSegmenter  # noqa: E402


def test_forward_pass_gives_per_pixel_logits_of_three_classes():
    net = build_segmenter_net().eval()
    assert 100_000 <= count_parameters(net) <= 500_000
    x = rgb_to_input(np.zeros((2, 128, 128, 3), np.uint8))
    assert x.shape == (2, 3, 128, 128) and float(x.min()) == -0.5
    with torch.no_grad():
        assert net(x).shape == (2, 3, 128, 128)
        assert net(rgb_to_input(np.zeros((80, 112, 3), np.uint8))).shape == (1, 3, 80, 112)


def test_iou_and_class_weights():
    target = np.array([0, 0, 1, 1, 2, 2])
    pred = np.array([0, 1, 1, 1, 2, 0])
    conf = confusion_matrix(pred, target)
    assert conf.sum() == 6 and conf[1, 1] == 2
    np.testing.assert_allclose(iou_per_class(conf), [1 / 3, 2 / 3, 1 / 2])
    w = class_weights(np.array([0] * 90 + [1] * 9 + [2]))
    assert w[0] < w[1] < w[2] and np.dot(w, [0.9, 0.09, 0.01]) == pytest.approx(1.0)


def test_split_keeps_every_scene_on_one_side():
    scene = np.repeat(np.arange(10), 4)
    train, val = split_by_scene(scene, 0.2, seed=0)
    assert len(train) + len(val) == 40 and len(val) == 8
    assert not set(scene[train]) & set(scene[val])


def test_a_short_training_run_saves_weights_the_segmenter_loads(tmp_path):
    rng = np.random.default_rng(0)
    labels = np.zeros((8, 32, 32), np.uint8)
    labels[:, 8:20, 8:20], labels[:, 20:28, 20:28] = 1, 2
    rgb = np.where(labels[..., None] == 1, [200, 150, 120], np.where(labels[..., None] == 2, [30, 200, 40], [60, 60, 60]))
    rgb = np.clip(rgb + rng.normal(0, 5, rgb.shape), 0, 255).astype(np.uint8)
    config = TrainSegmenterConfig(epochs=1, batch_size=4, threads=1, val_fraction=0.25,
                                  net=SegmenterNetConfig(channels=(8, 16), full_res_channels=4, input_size_px=32))
    lines = []
    net, history, _ = train_segmenter(rgb, labels, np.arange(8), config, log=lines.append)
    assert len(history) == 1 and "IoU hand" in lines[-1] and np.isfinite(history[0]["train_loss"])
    pt, js = save_segmenter(net, config.net, tmp_path / "seg.pt", {"validation": history[-1]})
    assert torch.load(pt, weights_only=True)["head.1.weight"].dtype == torch.float16
    seg = LearnedSegmenter(pt)
    assert seg.config.channels == (8, 16)
    assert seg.probabilities(rgb[0]).shape == (32, 32, 3)
    assert all(i.mask.shape == (32, 32) for i in seg.segment(rgb[0]))


def test_depth_is_read_relative_to_the_hand_with_holes_as_far():
    from handoverkit.perception.segmenter import depth_feature

    d = np.array([[0.0, 0.7, 0.85], [1.0, 1.5, np.nan]], np.float32)
    np.testing.assert_allclose(depth_feature(d, 0.85), [[1.0, -0.5, 0.0], [0.5, 1.0, 1.0]], atol=1e-6)
    stack = depth_feature(np.stack([d, d]), np.array([0.85, 0.7]))
    assert stack.shape == (2, 2, 3) and stack[1, 0, 1] == pytest.approx(0.0)
    x = rgb_to_input(np.zeros((2, 3, 3), np.uint8), depth_feature(d, 0.85))
    assert x.shape == (1, 4, 2, 3) and float(x[0, 3].max()) == pytest.approx(0.5)
    with pytest.raises(Exception, match="depth must have"):
        rgb_to_input(np.zeros((2, 3, 3), np.uint8), np.zeros((3, 2)))


def test_a_depth_reading_segmenter_trains_and_asks_for_depth(tmp_path):
    from handoverkit.core.errors import ConfigError
    from handoverkit.perception.segmenter import depth_feature

    labels = np.zeros((6, 32, 32), np.uint8)
    labels[:, 8:20, 8:20], labels[:, 20:28, 20:28] = 1, 2
    rgb = np.full((6, 32, 32, 3), 90, np.uint8)  # colour says nothing: depth must
    depth_m = np.where(labels == 2, 0.75, np.where(labels == 1, 0.8, 1.4)).astype(np.float32)
    feats = depth_feature(depth_m, np.full(6, 0.8))
    config = TrainSegmenterConfig(epochs=1, batch_size=3, threads=1, val_fraction=0.34,
                                  net=SegmenterNetConfig(channels=(8, 16), full_res_channels=4, input_size_px=32,
                                                         depth_input=True))
    net, history, _ = train_segmenter(rgb, labels, np.arange(6), config, log=lambda _: None, depth=feats)
    with pytest.raises(ConfigError):
        train_segmenter(rgb, labels, np.arange(6), config, log=lambda _: None)  # depth missing
    pt, _ = save_segmenter(net, config.net, tmp_path / "seg.pt", {})
    seg = LearnedSegmenter(pt)
    assert seg.config.depth_input
    assert seg.probabilities(rgb[0], depth_m[0], 0.8).shape == (32, 32, 3)
    with pytest.raises(ConfigError, match="trained with depth"):
        seg.probabilities(rgb[0])
    with pytest.raises(ConfigError, match="crop's shape"):
        seg.probabilities(rgb[0], depth_m[0, :10], 0.8)


def test_the_pretrained_encoder_segmenter_trains_its_decoder_only_and_ships_it_alone(tmp_path):
    from handoverkit.core.errors import ConfigError

    labels = np.zeros((4, 64, 64), np.uint8)
    labels[:, 10:40, 10:40], labels[:, 40:60, 40:60] = 1, 2
    rgb = np.where(labels[..., None] == 1, [200, 150, 120], np.where(labels[..., None] == 2, [30, 200, 40], [60, 60, 60]))
    rgb = rgb.astype(np.uint8)
    depth = np.where(labels == 2, -0.2, 0.0).astype(np.float32)
    config = TrainSegmenterConfig(epochs=1, batch_size=2, threads=1, val_fraction=0.5,
                                  net=SegmenterNetConfig(encoder="efficientnet-lite0", decoder_channels=16,
                                                         input_size_px=64, depth_input=True))
    net, history, _ = train_segmenter(rgb, labels, np.arange(4), config, log=lambda _: None, depth=depth)
    from handoverkit.perception.encoders import build_efficientnet_lite0

    imagenet = build_efficientnet_lite0(pretrained=True).state_dict()
    assert all(torch.equal(v, imagenet[k[len("encoder."):]]) for k, v in net.state_dict().items()
               if k.startswith("encoder."))  # frozen: batch-norm statistics included
    assert count_parameters(net, trainable=True) < 0.05 * count_parameters(net)
    pt, _ = save_segmenter(net, config.net, tmp_path / "seg.pt", {})
    assert not any(k.startswith("encoder.") for k in torch.load(pt, weights_only=True))
    assert pt.stat().st_size < 200_000
    seg = LearnedSegmenter(pt)
    assert seg.config.encoder == "efficientnet-lite0"
    assert seg.probabilities(rgb[0], np.full((64, 64), 0.8, np.float32), 0.8).shape == (64, 64, 3)
    with pytest.raises(ConfigError, match="encoder must be one of unet, efficientnet-lite0"):
        SegmenterNetConfig(encoder="resnet")
    with pytest.raises(ConfigError, match="multiple of 32"):
        SegmenterNetConfig(encoder="efficientnet-lite0", input_size_px=48)
