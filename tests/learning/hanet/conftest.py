"""One torch thread: the machine's two cores are shared, and more threads only contend."""
import pytest


@pytest.fixture(autouse=True)
def _one_torch_thread():
    import torch

    torch.set_num_threads(1)


def pytest_configure(config):
    config.addinivalue_line("markers", "slow(reason): a test over 20 s (a real Flower run); the reason says why")
