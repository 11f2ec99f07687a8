"""Robots behind one interface: simulated (MuJoCo), real (Franka, UR, optional extras), replayed.

Only `base` is imported here, so that a pipeline importing the interface pulls in no simulator
and no vendor library.
"""
from handoverkit.control.robots.base import HandoverTask, IKSolution, ImpedanceGains, Indicator, Robot, Wrench

__all__ = ["HandoverTask", "IKSolution", "ImpedanceGains", "Indicator", "Robot", "Wrench"]
