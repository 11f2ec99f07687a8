"""HANet (seed 001): the parallel-jaw handover affordance network, its data format, centralised
training and federated training on Flower (`hanet.federated`).

Submodules import torch (model, train) or Flower (federated) at module level; import them directly,
e.g. `from handoverkit.learning.hanet.model import build_hanet`. `dataset` and `toy` need numpy only.
"""
