"""The HANet ClientApp: trains the global model on its site's data for `local-epochs` epochs and
sends back the model arrays and two metrics (never images or labels).

A SuperNode names its data with `--node-config "data-dir=..."`; in simulation partition-id i picks
the i-th of the run config's site-dirs.
"""
from __future__ import annotations

import os
from typing import cast

import torch
from flwr.app import ArrayRecord, Context, Message, MetricRecord, RecordDict
from flwr.clientapp import ClientApp

from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet.dataset import SiteData, load_site
from handoverkit.learning.hanet.federated.mods import dp_clipping_mod, record_outgoing_mod
from handoverkit.learning.hanet.federated.task import RunSettings, exchanged_state, load_exchanged, model_from
from handoverkit.learning.hanet.train import TrainConfig, evaluate, train_epochs

__all__ = ["app"]

app = ClientApp(mods=[record_outgoing_mod, dp_clipping_mod])


def _site(settings: RunSettings, context: Context) -> SiteData:
    if "data-dir" in context.node_config:
        return load_site(str(context.node_config["data-dir"]))
    pid = int(context.node_config.get("partition-id", -1))
    if not 0 <= pid < len(settings.site_dirs):
        raise ConfigError(f"partition-id {pid} has no site folder: run config site-dirs holds {len(settings.site_dirs)}"
                          " (or give the SuperNode --node-config data-dir=...)")
    return load_site(settings.site_dirs[pid])


def _model(settings: RunSettings, msg: Message):
    return load_exchanged(model_from(settings), msg.content.array_records["arrays"].to_torch_state_dict())


@app.train()
def train(msg: Message, context: Context) -> Message:
    torch.set_num_threads(1)
    settings = RunSettings.from_config(context.run_config)
    server_round = int(cast(int, msg.content.config_records["config"].get("server-round", 0)))
    pid = int(context.node_config.get("partition-id", -1))
    if settings.fault_round and server_round == settings.fault_round and pid == settings.fault_partition:
        os._exit(3)  # the robustness test's dead client: the process vanishes without a reply
    data = _site(settings, context)
    model = _model(settings, msg)
    loss = train_epochs(model, data, TrainConfig(lr=settings.lr, batch_size=settings.batch_size,
                                                 epochs=settings.local_epochs, seed=settings.seed + 1000 * server_round + pid,
                                                 augment=settings.augment))
    content = RecordDict({"arrays": ArrayRecord(exchanged_state(model)),
                          "metrics": MetricRecord({"train-loss": float(loss), "num-examples": len(data)})})
    return Message(content=content, reply_to=msg)


@app.evaluate()
def evaluate_local(msg: Message, context: Context) -> Message:
    torch.set_num_threads(1)
    settings = RunSettings.from_config(context.run_config)
    data = _site(settings, context)
    r = evaluate(_model(settings, msg), data)
    content = RecordDict({"metrics": MetricRecord({"eval-loss": r.loss, "eval-success": r.success,
                                                   "num-examples": len(data)})})
    return Message(content=content, reply_to=msg)
