"""One torch thread (the machine's two cores are shared) and a small synthetic data set."""
import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _one_torch_thread():
    import torch

    torch.set_num_threads(1)
    torch.manual_seed(0)


@pytest.fixture(scope="session")
def synth_dir(tmp_path_factory):
    from handoverkit.learning.ahg.synthetic import write_synthetic

    return write_synthetic(tmp_path_factory.mktemp("dex") / "syn", 24, seed=3, shard_size=10)


@pytest.fixture(scope="session")
def mixed_sample():
    """One synthetic sample with both graspable and not-graspable points for several taxonomies."""
    from handoverkit.learning.ahg.synthetic import make_synthetic

    one = make_synthetic(8, seed=3).subset(np.array([6]))  # a thin cylinder: pen and palmar pinch points
    frac = one.graspable[0].mean(axis=0)
    assert ((frac > 0) & (frac < 1)).sum() >= 2
    return one
