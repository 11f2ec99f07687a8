"""Hold and release sensing against the simulator's truth, pooled from results files.

Run:  .venv/bin/python scripts/sensing_agreement.py runs/soft1-spine/episodes.jsonl runs/oracle_rates/oracle_rates.jsonl

The episodes come from any command that writes results (`handoverkit experiment soft-1`,
`scripts/oracle_rates.py`, `handoverkit episode`); this script only reads them.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from handoverkit.bench.sensing_report import sensing_table
from handoverkit.core.errors import HandoverkitError
from handoverkit.core.outcomes import read_outcomes


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", nargs="+", type=Path, help="JSON-lines results files")
    args = p.parse_args(argv)
    outcomes = []
    for path in args.results:
        if not path.is_file():
            print(f"error: {path}: no such results file", file=sys.stderr)
            return 2
        try:
            outcomes += read_outcomes(path)
        except (HandoverkitError, ValueError, KeyError) as exc:
            print(f"error: {path}: {exc}", file=sys.stderr)
            return 2
    print(sensing_table(outcomes))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
