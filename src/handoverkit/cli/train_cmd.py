"""`handoverkit train ahg-net ...`: AHG-Net (seed 002) trained on a handoverkit-dex/1 folder
(docs/dexterous_net.md), with every option of `python -m handoverkit.learning.ahg.train`.

    handoverkit train ahg-net --data runs/dex_sim_ahg/train --val-data runs/dex_sim_ahg/val \\
        --quat-frame normal --epochs 30 --time-limit-s 840 --out runs/ahg/ahg-sim.pt

The sidecar (OUT.json) records the command as `handoverkit train ahg-net` with the options that
differ from their defaults. Errors are one line (`handoverkit: error: ...`, exit 2).
"""
from __future__ import annotations

import argparse

from handoverkit.cli.messages import fail
from handoverkit.core.errors import HandoverkitError

__all__ = ["add_parser", "cmd_train_ahg", "options_argv"]

PROG = "handoverkit train ahg-net"


def options_argv(args: argparse.Namespace, parser: argparse.ArgumentParser) -> list[str]:
    """The command-line options that give `args` (those not at their default), for the sidecar."""
    out: list[str] = []
    for action in parser._actions:
        if not action.option_strings or action.dest == "help":
            continue
        value = getattr(args, action.dest, action.default)
        if value == action.default:
            continue
        flag = action.option_strings[-1]
        out += [flag] if isinstance(action, argparse._StoreTrueAction) else [flag, str(value)]
    return out


def cmd_train_ahg(args: argparse.Namespace) -> int:
    from handoverkit.learning.ahg.train import run
    from handoverkit.learning.ahg.train_options import train_parser

    try:
        run(args, options_argv(args, train_parser()), command=PROG)
    except HandoverkitError as exc:
        return fail(str(exc))
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add `train` (with `ahg-net`) to the subcommands of `handoverkit`."""
    from handoverkit.learning.ahg.train_options import train_parser

    train = sub.add_parser("train", help="train the project's networks on data it generates")
    tsub = train.add_subparsers(dest="train_cmd", required=True)
    p = tsub.add_parser("ahg-net", parents=[train_parser(prog=PROG, add_help=False)],
                        help="AHG-Net, the dexterous grasp network (seed 002), on a handoverkit-dex/1 folder",
                        description="Train AHG-Net on handoverkit-dex/1 samples (docs/dexterous_net.md); writes "
                                    "OUT, OUT.json (command, data, time, metrics) and a .history.jsonl.")
    p.set_defaults(func=cmd_train_ahg)
