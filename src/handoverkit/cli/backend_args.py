"""The `--backend` / `--address` options of every command that runs episodes through the batch
runner, in a module of their own so that subcommand modules and cli/main.py share them without
importing each other."""
from __future__ import annotations

import argparse


def add_backend_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="where the episodes run: local processes (default) or Ray (--jobs CPUs of a local Ray, "
                        "or a cluster's with --address; needs the ray extra)")
    p.add_argument("--address", metavar="ADDR", help="a running Ray cluster's address HOST:PORT (with --backend ray)")


__all__ = ["add_backend_args"]
