"""The one-line error of the subcommands that report their own failures: `handoverkit: error: ...`
on stderr (whitespace folded to one line), and the exit code to return. Outside the layers, beside
plugins.py, because bench's offline experiments are such commands too and bench may not import cli."""
from __future__ import annotations

import sys
from typing import TextIO


def fail(message: str, code: int = 2, stream: TextIO | None = None) -> int:
    print(f"handoverkit: error: {' '.join(message.split())}", file=stream or sys.stderr)
    return code


__all__ = ["fail"]
