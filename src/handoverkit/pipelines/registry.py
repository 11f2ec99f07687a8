"""The pipeline registry: one entry per seed system, with its strategy class and config class.

A new pipeline is one folder (config.py, perception.py, grasp.py, strategy.py) whose `__init__.py`
calls `register_pipeline(...)`, plus one import line in `pipelines/__init__.py`. Everything else (CLI choices and help, `--set`, the experiments, the
contract test) reads this registry.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from handoverkit.control.handover import HandoverSpine, HandoverStrategy
from handoverkit.core.effector import EffectorKind
from handoverkit.core.overrides import apply_overrides
from handoverkit.core.registry import Registry


@dataclass(frozen=True)
class PipelineEntry:
    name: str
    strategy: type[HandoverStrategy]
    config: type | None  # the strategy's config dataclass (its constructor's one argument), if any
    summary: str  # one line, for `pipeline list` and the CLI's help

    @property
    def effector_kind(self) -> EffectorKind | None:
        return self.strategy.effector_kind

    def default_config(self) -> Any:
        return None if self.config is None else self.config()

    def build(self, config: Any = None, overrides: tuple[str, ...] = ()) -> HandoverSpine:
        """A fresh policy (the spine driving this strategy) for one run of episodes."""
        if self.config is None:
            if overrides:
                from handoverkit.core.errors import ConfigError

                raise ConfigError(f"{self.name} has no configuration to --set")
            return HandoverSpine(self.strategy())
        cfg = apply_overrides(config if config is not None else self.config(), overrides)
        return HandoverSpine(self.strategy(cfg))  # type: ignore[call-arg]  # a configured strategy takes its config

    def __call__(self) -> HandoverSpine:
        return self.build()


PIPELINES: Registry[PipelineEntry] = Registry("pipeline")


def register_pipeline(strategy: type[HandoverStrategy], config: type | None, summary: str,
                      registry: Registry[PipelineEntry] = PIPELINES) -> PipelineEntry:
    return registry.add(strategy.name, PipelineEntry(strategy.name, strategy, config, summary))


__all__ = ["PIPELINES", "PipelineEntry", "register_pipeline"]
