"""What the ServerApp and the ClientApp share: the run configuration (keys and defaults are in
app/pyproject.toml [tool.flwr.app.config]), the model it names and array conversions."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet.model import HANet, HANetConfig, build_hanet

__all__ = ["APP_DIR", "RunSettings", "exchanged_state", "load_exchanged", "model_from"]

APP_DIR = Path(__file__).with_name("app")  # the Flower app folder `flwr run` is given


def _split(value: object) -> tuple[str, ...]:
    return tuple(p for p in str(value).split(",") if p)


@dataclass(frozen=True, kw_only=True)
class RunSettings:
    """The run configuration, typed and checked once."""

    rounds: int
    local_epochs: int
    lr: float
    batch_size: int
    backbone: str
    depth_only: bool
    rgb_encoder: str  # HANetConfig.rgb_encoder: resnet or efficientnet-lite0 (frozen; its tensors never travel)
    site_dirs: tuple[str, ...]  # simulation: partition-id i trains on site_dirs[i]
    test_dirs: tuple[str, ...]  # the server evaluates the global model on each every round
    history_file: str  # JSON lines, one per (round, test set); "" for none
    model_out: str  # where the server saves the final global model; "" for none
    round_timeout_s: float  # the server waits this long for replies, then aggregates what came
    min_clients: int  # replies (and connected nodes) a round needs
    straggler_grace_s: float  # > 0: a round waits at most this long after min-clients replies (0: round-timeout-s)
    dp_mode: str  # off, server (server-side clipping) or client (clipping in the client mod)
    dp_noise_multiplier: float
    dp_clipping_norm: float
    record_dir: str  # test and audit hook: the client mod writes every outgoing message's content here
    fault_partition: int  # test hook: this partition's ClientApp process exits mid-training...
    fault_round: int  # ... in this round (0: never)
    seed: int
    augment: bool = False  # TrainConfig.augment: each client's samples mirrored and rolled by 45 deg steps

    @classmethod
    def from_config(cls, c: Mapping[str, Any]) -> RunSettings:
        try:
            s = cls(rounds=int(c["num-server-rounds"]), local_epochs=int(c["local-epochs"]), lr=float(c["lr"]),
                    batch_size=int(c["batch-size"]), backbone=str(c["backbone"]), depth_only=bool(c["depth-only"]),
                    rgb_encoder=str(c.get("rgb-encoder", "resnet")), site_dirs=_split(c["site-dirs"]), test_dirs=_split(c["test-dirs"]),
                    history_file=str(c["history-file"]), model_out=str(c["model-out"]),
                    round_timeout_s=float(c["round-timeout-s"]), min_clients=int(c["min-clients"]),
                    straggler_grace_s=float(c.get("straggler-grace-s", 0.0)),
                    dp_mode=str(c["dp-mode"]), dp_noise_multiplier=float(c["dp-noise-multiplier"]),
                    dp_clipping_norm=float(c["dp-clipping-norm"]), record_dir=str(c["record-dir"]),
                    fault_partition=int(c["fault-partition"]), fault_round=int(c["fault-round"]), seed=int(c["seed"]),
                    augment=bool(c.get("augment", False)))
        except KeyError as exc:
            raise ConfigError(f"run config lacks {exc.args[0]!r} (see app/pyproject.toml [tool.flwr.app.config])") from None
        if s.rounds < 1 or s.local_epochs < 1 or s.min_clients < 1 or s.round_timeout_s <= 0 or s.straggler_grace_s < 0:
            raise ConfigError("num-server-rounds, local-epochs and min-clients must be >= 1, round-timeout-s > 0 and"
                              " straggler-grace-s >= 0")
        if s.dp_mode not in ("off", "server", "client"):
            raise ConfigError(f"dp-mode {s.dp_mode!r}; accepted: off, server, client")
        if s.dp_mode != "off" and (s.dp_clipping_norm <= 0 or s.dp_noise_multiplier < 0):
            raise ConfigError("with dp-mode server or client, dp-clipping-norm must be > 0 and dp-noise-multiplier >= 0")
        return s

    @property
    def model_config(self) -> HANetConfig:
        return HANetConfig(backbone=self.backbone, depth_only=self.depth_only, rgb_encoder=self.rgb_encoder)


def model_from(settings: RunSettings) -> HANet:
    return build_hanet(settings.model_config)


def exchanged_state(model: HANet) -> dict:
    """The tensors that travel: every trained parameter (GroupNorm keeps no running statistics). A frozen
    pretrained encoder stays out: every node builds the same one from its wheel, so it is neither sent,
    averaged nor given DP noise."""
    frozen = model.frozen_state_keys()
    return {k: v.detach().cpu() for k, v in model.state_dict().items() if k not in frozen}


def load_exchanged(model: HANet, state: Mapping[str, Any]) -> HANet:
    """Load exchanged arrays into `model`: exactly its non-frozen tensors, or a one-line ConfigError."""
    missing, unexpected = model.load_state_dict(dict(state), strict=False)
    missing = sorted(set(missing) - model.frozen_state_keys())
    if missing or unexpected:
        raise ConfigError(f"the exchanged arrays do not fit this HANet ({model.config.backbone}, rgb_encoder="
                          f"{model.config.rgb_encoder}): missing {missing[:3]}, unexpected {sorted(unexpected)[:3]}")
    return model
