"""User plugins: modules imported for what they register (objects, scenes, pipelines, arms, ...).

A plugin is a module by dotted name (`my_lab.objects`), a Python file (`my_objects.py`), or either
with a function to call after the import (`my_lab.objects:register`, `my_objects.py:register`), or
an object file (`my_mug.json`, `handoverkit object add`), whose object is registered.
Installed packages offer plugins through the `handoverkit.plugins` entry-point group:

    [project.entry-points."handoverkit.plugins"]
    my-objects = "my_lab.objects"

Every failure (no such module or file, an error raised while importing it) becomes one
ConfigError that names the plugin and the underlying error. Loading the same plugin twice imports
it once, so registrations are not repeated. `loaded_plugins()` lists what was loaded, in order, for
worker processes to load the same (they are spawned, and start with the built-in registries only).
"""
from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Iterable
from importlib.metadata import entry_points
from pathlib import Path
from types import ModuleType

from handoverkit.core.errors import ConfigError

ENTRY_POINT_GROUP = "handoverkit.plugins"

_LOADED: dict[str, ModuleType] = {}  # plugin spec (resolved) -> its module


def load_plugins(modules: Iterable[str]) -> list[ModuleType]:
    """Import each plugin (dotted name or .py file, optionally `:function` to call); returns the modules."""
    out = [_load(str(spec)) for spec in modules]
    _sync_policies()
    return out


def load_entry_point_plugins() -> list[ModuleType]:
    """Import the plugins that installed packages declare in the `handoverkit.plugins` group."""
    out = []
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        dist = f" of {ep.dist.name}" if ep.dist is not None else ""
        try:
            out.append(_load(ep.value))
        except ConfigError as exc:
            raise ConfigError(f"entry point {ep.name!r}{dist} ({ENTRY_POINT_GROUP}): {exc}") from None
    _sync_policies()
    return out


def loaded_plugins() -> tuple[str, ...]:
    """The plugins loaded so far in this process, as `load_plugins` takes them."""
    return tuple(_LOADED)


def _sync_policies() -> None:
    """POLICIES copies PIPELINES when bench.policies is imported: add pipelines registered since."""
    policies = sys.modules.get("handoverkit.bench.policies")
    if policies is None:
        return  # imported later, it copies them all
    from handoverkit.pipelines import PIPELINES

    for name in PIPELINES:
        if name not in policies.POLICIES:
            policies.POLICIES.add(name, PIPELINES.get(name))


def _split(spec: str) -> tuple[str, str | None]:
    """'target' or 'target:function' (a Windows drive letter's colon is not a separator)."""
    head, sep, func = spec.rpartition(":")
    if sep and func.isidentifier() and head and not (len(head) == 1 and head.isalpha()):
        return head, func
    return spec, None


def _is_file(target: str) -> bool:
    return target.lower().endswith((".py", ".json")) or "/" in target or "\\" in target


def _load(spec: str) -> ModuleType:
    target, func = _split(spec.strip())
    if not target:
        raise ConfigError("plugin '': give a module name (my_lab.objects) or a Python file (my_objects.py)")
    if _is_file(target):
        path = Path(target).expanduser().resolve()
        key = str(path) + (f":{func}" if func else "")
    else:
        path, key = None, spec.strip()
    if key in _LOADED:
        return _LOADED[key]
    if path is not None and path.suffix.lower() == ".json":  # an object file: sim registers its object
        from handoverkit.sim.object_files import register_object_file

        register_object_file(path)
        _LOADED[key] = sys.modules["handoverkit.sim.object_files"]
        return _LOADED[key]
    module = _import_file(spec, path) if path is not None else _import_module(spec, target)
    if func is not None:
        fn = getattr(module, func, None)
        if not callable(fn):
            raise ConfigError(f"plugin {spec!r}: module {module.__name__} has no function {func!r}")
        try:
            fn()
        except Exception as exc:
            raise ConfigError(f"plugin {spec!r}: {func}() raised {_describe(exc)}") from exc
    _LOADED[key] = module
    return module


def _describe(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _import_module(spec: str, name: str) -> ModuleType:
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        # Only when the plugin itself (or its package) is missing; a module the plugin imports
        # that is missing is an error inside the plugin, reported as such below.
        if exc.name is not None and (name == exc.name or name.startswith(exc.name + ".")):
            raise ConfigError(f"plugin {spec!r}: no module named {exc.name!r} on the Python path; give an installed "
                              "module's dotted name, or the path of a Python file (my_objects.py)") from None
        raise ConfigError(f"plugin {spec!r} failed to import: {_describe(exc)}") from exc
    except Exception as exc:
        raise ConfigError(f"plugin {spec!r} failed to import: {_describe(exc)}") from exc


def _import_file(spec: str, path: Path) -> ModuleType:
    if not path.is_file():
        raise ConfigError(f"plugin {spec!r}: no such file {str(path)!r}; give a Python file (my_objects.py) "
                          "or an installed module's dotted name")
    if path.suffix != ".py":
        raise ConfigError(f"plugin {spec!r}: {str(path)!r} is not a .py file")
    # A module name that is the same for the same file in every process, so what the plugin
    # defines pickles into spawned workers that load the same plugin.
    name = f"handoverkit_plugin_{path.stem}_{hashlib.sha1(str(path).encode()).hexdigest()[:8]}"
    if not name.isidentifier():
        name = f"handoverkit_plugin_{hashlib.sha1(str(path).encode()).hexdigest()[:12]}"
    module_spec = importlib.util.spec_from_file_location(name, path)
    if module_spec is None or module_spec.loader is None:
        raise ConfigError(f"plugin {spec!r}: {str(path)!r} cannot be imported as a Python module")
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[name] = module  # dataclasses and pickle look the module up while it runs
    try:
        module_spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[name]
        raise ConfigError(f"plugin {spec!r} failed to import: {_describe(exc)}") from exc
    return module


__all__ = ["ENTRY_POINT_GROUP", "load_entry_point_plugins", "load_plugins", "loaded_plugins"]
