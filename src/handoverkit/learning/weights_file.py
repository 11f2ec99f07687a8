"""A trained net on disk: its weights in PATH (.pt) and a JSON sidecar PATH.json that names the
format and holds the config and whatever else the trainer records (metrics, provenance)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def save_weights(path: str | Path, state_dict: dict[str, Any], fmt: str, config: dict[str, Any], **extra: object) -> Path:
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(state_dict, path)
    sidecar = {"format": fmt, "config": config, **extra}
    path.with_suffix(path.suffix + ".json").write_text(json.dumps(sidecar, indent=2))
    return path


__all__ = ["save_weights"]
