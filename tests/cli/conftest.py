"""Fixtures of the command-line tests."""
import pytest


@pytest.fixture(scope="module")
def small_affordance_weights(tmp_path_factory):
    """Small untrained affordance weights: a command's plumbing does not depend on what the net learned."""
    pytest.importorskip("torch")
    from handoverkit.learning.affordance_model import AffordanceNetConfig, build_affordance_net, save_affordance_net

    path = tmp_path_factory.mktemp("w") / "aff.pt"
    cfg = AffordanceNetConfig(channels=(8, 16), input_width_px=64, input_height_px=48)
    save_affordance_net(build_affordance_net(cfg), cfg, path, {"command": "test"})
    return str(path)
