"""Client mods: conditional DP clipping and a recorder of everything a client sends."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from flwr.app import Context, Message, MessageType
from flwr.clientapp.mod import fixedclipping_mod
from flwr.clientapp.typing import ClientAppCallable
from flwr.common.differential_privacy_constants import KEY_CLIPPING_NORM

__all__ = ["dp_clipping_mod", "record_outgoing_mod"]


def dp_clipping_mod(msg: Message, context: Context, call_next: ClientAppCallable) -> Message:
    """Flower's fixedclipping_mod where the server asked for client-side clipping (a training message
    whose config holds the clipping norm); otherwise the message passes through unchanged."""
    if msg.metadata.message_type == MessageType.TRAIN and any(
            KEY_CLIPPING_NORM in c for c in msg.content.config_records.values()):
        return fixedclipping_mod(msg, context, call_next)
    return call_next(msg, context)


def record_outgoing_mod(msg: Message, context: Context, call_next: ClientAppCallable) -> Message:
    """The outermost mod: where the run config names a record-dir, write the content of the reply
    this client sends (every array and every metric and config entry) for inspection."""
    reply = call_next(msg, context)
    folder = str(context.run_config.get("record-dir", ""))
    if not folder or reply.has_error():
        return reply
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"p{context.node_config.get('partition-id', 'x')}_{msg.metadata.message_type}_{os.getpid()}_{msg.metadata.message_id[:8]}"
    content = reply.content
    arrays = {f"{rk}/{k}": a.numpy() for rk, rec in content.array_records.items() for k, a in rec.items()}
    np.savez(out / f"{stem}.npz", **{k.replace("/", "__"): v for k, v in arrays.items()})
    meta = {"message_type": msg.metadata.message_type,
            "record_kinds": {k: type(v).__name__ for k, v in content.items()},
            "metrics": {rk: dict(rec) for rk, rec in content.metric_records.items()},
            "configs": {rk: {k: str(v) for k, v in rec.items()} for rk, rec in content.config_records.items()}}
    (out / f"{stem}.json").write_text(json.dumps(meta, default=str))
    return reply
