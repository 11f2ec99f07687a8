"""Reading a JSON file a user may have handed over: missing, truncated, of another format.

Every reader of the project's own JSON formats (recorded camera frames, data-set manifests,
weights sidecars) needs the same first checks and one-line errors; each raises its own error type.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from handoverkit.core.errors import HandoverkitError


def read_format_json(path: Path, fmt: str, error: type[HandoverkitError], *, what: str = "file") -> dict[str, Any]:
    """The JSON object in `path`, whose "format" is `fmt`; else `error` with a one-line reason."""
    if not path.is_file():
        raise error(f"missing {what} {path}")
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise error(f"{path} is not valid JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != fmt:
        got = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise error(f"{path}: format {got!r}, expected {fmt!r}")
    return data


__all__ = ["read_format_json"]
