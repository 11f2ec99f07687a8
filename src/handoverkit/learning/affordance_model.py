"""The affordance segmenter's network on the training side: saving with its JSON sidecar, metrics.

The network (`build_affordance_net`, `AffordanceNetConfig`, `to_input`, `depth_feature`) lives in
`handoverkit.perception.affordance_segmenter`, because perception, which runs it, sits above
learning in the layers; this module re-exports it for training code. Saved weights are a float16
state_dict (`affordance.pt`) beside `affordance.json`: the classes (UMD order), the network's
config, the command that made them, the data, the training time and the metrics.
"""
from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path

from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.learning.segmenter_model import class_weights, confusion_matrix, count_parameters, iou_per_class
from handoverkit.perception.affordance_segmenter import (
    AffordanceNetConfig,
    build_affordance_net,
    depth_feature,
    load_affordance_net,
    saved_keys,
    to_input,
)


def save_affordance_net(net, config: AffordanceNetConfig, path: str | Path, meta: dict) -> tuple[Path, Path]:
    """Write `path` (float16 state_dict; of a pretrained-encoder net only what training changed,
    `saved_keys`) and its .json (classes, net config, `meta`), each atomically."""
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    full = net.state_dict()
    state = {k: full[k].detach().half() if full[k].is_floating_point() else full[k].detach()
             for k in saved_keys(net, config)}
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    torch.save(state, tmp)
    tmp.replace(path)
    json_path = path.with_suffix(".json")
    tmp = json_path.with_name(f".{json_path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps({"classes": list(UMD_AFFORDANCES), "net": asdict(config), **meta}, indent=2))
    tmp.replace(json_path)
    return path, json_path


__all__ = ["AffordanceNetConfig", "build_affordance_net", "class_weights", "confusion_matrix", "count_parameters",
           "depth_feature", "iou_per_class", "load_affordance_net", "save_affordance_net", "to_input"]
