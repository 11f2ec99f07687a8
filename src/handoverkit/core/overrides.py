"""`--set field=value` for any frozen config dataclass: values parsed by the field's declared
type, nested fields by dots (`stability.median_of=7`), unknown fields named with the accepted ones."""
from __future__ import annotations

import dataclasses
import enum
import math
import typing
from typing import Any, cast

from handoverkit.core.errors import ConfigError


def _parse(text: str, tp: Any, name: str) -> Any:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        if type(None) in args and text.lower() in ("none", "null", ""):
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _parse(text, a, name)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if errors else f"{name}: cannot parse {text!r}")
    if origin is tuple:
        parts = [p for p in text.strip("()[] ").split(",") if p.strip()]
        item_types = [args[0]] * len(parts) if len(args) == 2 and args[1] is Ellipsis else list(args)
        if len(parts) != len(item_types):
            raise ConfigError(f"{name} takes {len(item_types)} comma-separated values, got {text!r}")
        return tuple(_parse(p.strip(), t, name) for p, t in zip(parts, item_types))
    if tp is bool:
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise ConfigError(f"{name} takes true or false, got {text!r}")
    if tp in (int, float):
        try:
            value = tp(text)
        except ValueError:
            raise ConfigError(f"{name} takes a{'n integer' if tp is int else ' number'}, got {text!r}") from None
        if not math.isfinite(value):
            raise ConfigError(f"{name} must be finite, got {text!r}")
        return value
    if tp is str:
        return text
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        try:
            return tp(text)
        except ValueError:
            raise ConfigError(f"{name} takes one of {', '.join(m.value for m in tp)}, got {text!r}") from None
    raise ConfigError(f"{name} cannot be set from the command line (type {tp})")


def apply_overrides(config: Any, assignments: list[str] | tuple[str, ...]) -> Any:
    """A copy of `config` with each `field=value` (or `outer.inner=value`) applied."""
    for item in assignments:
        if "=" not in item:
            raise ConfigError(f"--set takes field=value, got {item!r}")
        key, text = item.split("=", 1)
        config = _set(config, key.strip().split("."), text.strip(), key.strip())
    return config


def _set(config: Any, path: list[str], text: str, full: str) -> Any:
    if not dataclasses.is_dataclass(config):
        raise ConfigError(f"{full}: {type(config).__name__} has no fields to set")
    fields = {f.name: f for f in dataclasses.fields(config)}
    if path[0] not in fields:
        raise ConfigError(f"unknown field {full!r} of {type(config).__name__}; accepted: {', '.join(sorted(fields))}")
    hints = typing.get_type_hints(type(config))
    if len(path) > 1:
        value = _set(getattr(config, path[0]), path[1:], text, full)
    else:
        value = _parse(text, hints[path[0]], full)
    return dataclasses.replace(cast(Any, config), **{path[0]: value})


__all__ = ["apply_overrides"]
