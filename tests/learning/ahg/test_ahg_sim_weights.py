"""The shipped ahg-sim weights (trained on the simulator's hold-tested grasps): they load through the
public API and give candidates in the caller's frame."""
import json

import numpy as np
import pytest

from handoverkit.learning.ahg.predict import SHIPPED_WEIGHTS, WEIGHTS_DIR, load_model, predict_grasps


@pytest.mark.parametrize("name, data, preset", [("ahg-sim", "dex_sim_ahg", "sim"),
                                                ("ahg-sim200", "dex_sim200_ahg", "sim200")])
def test_the_simulator_trained_weights_load_and_predict_on_a_camera_frame_cloud(name, data, preset):
    import torch

    torch.set_num_threads(1)
    side = json.loads((WEIGHTS_DIR / SHIPPED_WEIGHTS[name]).with_suffix(".pt.json").read_text())
    assert data in side["data"] and side["command"].startswith(f"scripts/train_ahg.py --preset {preset} ")
    model = load_model(name)
    assert model.config.per_taxonomy and model.config.quat_frame == "normal"
    rng = np.random.default_rng(0)
    d = rng.normal(size=(400, 3))
    pts = 0.04 * d / np.linalg.norm(d, axis=1, keepdims=True)
    pts = pts[pts[:, 2] < 0] + [0.0, 0.0, 0.45]  # the near half of a 8 cm ball 45 cm in front of the camera
    pred = predict_grasps(model, pts, viewpoint_m=np.zeros(3))
    assert pred.score.shape == (256, 5) and np.all((pred.score >= 0) & (pred.score <= 1))
    best = pred.candidates[0]
    assert best.taxonomy in model.config.output_names and np.linalg.norm(best.quat_wxyz) == pytest.approx(1, abs=1e-5)
    assert np.linalg.norm(best.position_m - [0, 0, 0.45]) < 0.12  # the hand at the ball, not somewhere else
