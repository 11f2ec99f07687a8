"""`handoverkit evaluate affordance|grasp|receiver ...`: a learned model's figures on a user's own
real data (a folder of frames or laser bags), with a picture per frame.

Each kind lives in its own module (`evaluate_<kind>_cmd.py`) with an `add_parser(subparsers)`; this
one only gathers them under `evaluate`.
"""
from __future__ import annotations

import argparse


def add_evaluate_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add `evaluate affordance`, `evaluate grasp` and `evaluate receiver`."""
    from handoverkit.cli import evaluate_affordance_cmd, evaluate_grasp_cmd, evaluate_receiver_cmd

    top = subparsers.add_parser("evaluate", help="a model's figures on your own real data, with a picture per frame")
    sub = top.add_subparsers(dest="evaluate_cmd", required=True)
    for module in (evaluate_affordance_cmd, evaluate_grasp_cmd, evaluate_receiver_cmd):
        module.add_parser(sub)


__all__ = ["add_evaluate_parser"]
