"""The affordance network learns: a few steps overfit one rendered image; weights round-trip with their JSON."""
import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import json

import numpy as np
import pytest

from handoverkit.learning.affordance_data import AffordanceDataConfig, scene_samples
from handoverkit.learning.affordance_model import AffordanceNetConfig, load_affordance_net, save_affordance_net
from handoverkit.learning.train_affordance import TrainAffordanceConfig, evaluate, train_affordance

pytestmark = pytest.mark.sim

torch = pytest.importorskip("torch")
SMALL_NET = AffordanceNetConfig(channels=(16, 32, 48), input_width_px=64, input_height_px=48)


def _one_image():
    cfg = AffordanceDataConfig(width_px=64, height_px=48, render_width_px=160, views_per_scene=4, closeup_prob=1.0,
                               table_camera_prob=0.0, objects_per_scene=(2, 2))
    samples = scene_samples(cfg, np.random.default_rng(5))
    s = max(samples, key=lambda s: (s["labels"] > 0).mean())
    return s["rgb"][None], s["labels"][None]


def test_overfits_one_image_and_saves(tmp_path):
    rgb, labels = _one_image()
    assert len(np.unique(labels)) >= 3
    cfg = TrainAffordanceConfig(epochs=120, batch_size=1, learning_rate=1e-2, threads=1, net=SMALL_NET, crop_px=0,
                                class_weight_power=0.0)
    idx = np.array([0])
    net, history, _ = train_affordance(rgb, labels, np.zeros(1, np.int32), cfg, log=lambda s: None, split=(idx, idx[:0]))
    assert history[-1]["train_loss"] < 0.25 * history[0]["train_loss"]
    result = evaluate(net, rgb, labels)
    assert result["pixel_accuracy"] > 0.9
    path, meta = save_affordance_net(net, SMALL_NET, tmp_path / "aff.pt", {"command": "test", "metrics": result})
    assert json.loads(meta.read_text())["net"]["input_width_px"] == 64
    loaded, config, sidecar = load_affordance_net(path)
    assert config == SMALL_NET and sidecar["command"] == "test"
    with torch.inference_mode():
        from handoverkit.learning.affordance_model import to_input

        agree = (loaded(to_input(rgb)).argmax(1).numpy() == net.eval()(to_input(rgb)).argmax(1).numpy()).mean()
    assert agree > 0.98  # float16 storage changes almost nothing
