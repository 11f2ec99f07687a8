"""AHG-Net, the anthropomorphic hand grasp network of seed 002 (Sec. IV): PointNet++ on a 256-point
partial object cloud, per point and grasp taxonomy a graspable score, approach depth, hand
orientation and 20 joint angles. Format and usage: docs/dexterous_net.md.

Submodules import torch where a net is built (model, pointnet2, losses, train, predict); dataset
and synthetic are numpy only. None imports handoverkit.sim: inference runs inside pipelines.
"""
