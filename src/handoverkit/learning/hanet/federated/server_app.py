"""The HANet ServerApp: FedAvg (optionally wrapped in Flower's DP fixed clipping), the global model
evaluated on every test folder after each round (JSON lines: round, test set, loss, success), and
the final model saved with its JSON sidecar.

A round waits at most round-timeout-s for replies and needs min-clients of them: a client that dies
mid-round costs one timeout, not the run (the seed waits for all three, which would stall). With
straggler-grace-s it costs that grace after the min-clients replies instead (grid.QuorumGrid).
"""
from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import torch
from flwr.app import ArrayRecord, ConfigRecord, Context, MetricRecord
from flwr.serverapp import Grid, ServerApp
from flwr.serverapp.strategy import (
    DifferentialPrivacyClientSideFixedClipping,
    DifferentialPrivacyServerSideFixedClipping,
    FedAvg,
    Strategy,
)

from handoverkit.learning.hanet.dataset import load_site
from handoverkit.learning.hanet.federated.grid import QuorumGrid
from handoverkit.learning.hanet.federated.task import RunSettings, exchanged_state, load_exchanged, model_from
from handoverkit.learning.hanet.model import save_hanet
from handoverkit.learning.hanet.train import evaluate

__all__ = ["app", "make_strategy"]

app = ServerApp()


def make_strategy(s: RunSettings) -> Strategy:
    # fraction_evaluate=0: the global model is judged on the held-out test folders by the server,
    # as in the seed, not on the clients' own training data.
    strategy: Strategy = FedAvg(fraction_train=1.0, fraction_evaluate=0.0, min_train_nodes=s.min_clients,
                                min_available_nodes=s.min_clients)
    wrappers = {"server": DifferentialPrivacyServerSideFixedClipping, "client": DifferentialPrivacyClientSideFixedClipping}
    if s.dp_mode in wrappers:
        strategy = wrappers[s.dp_mode](strategy, noise_multiplier=s.dp_noise_multiplier,
                                       clipping_norm=s.dp_clipping_norm, num_sampled_clients=s.min_clients)
    return strategy


@app.main()
def main(grid: Grid, context: Context) -> None:
    torch.set_num_threads(1)
    s = RunSettings.from_config(context.run_config)
    torch.manual_seed(s.seed)
    model = model_from(s)
    tests = {d: load_site(d) for d in s.test_dirs}
    history = Path(s.history_file) if s.history_file else None
    if history is not None:
        history.parent.mkdir(parents=True, exist_ok=True)
        history.write_text("")
    t0 = time.perf_counter()

    def evaluate_global(server_round: int, arrays: ArrayRecord) -> MetricRecord:
        load_exchanged(model, arrays.to_torch_state_dict())
        out: dict[str, Any] = {}
        for k, (name, data) in enumerate(tests.items()):
            r = evaluate(model, data)
            out[f"loss-{k}"], out[f"success-{k}"] = r.loss, r.success
            if history is not None:
                row = {"mode": "federated", "round": server_round, "test_set": name, "loss": r.loss, "success": r.success,
                       "count": r.count, "local_epochs": s.local_epochs, "dp_mode": s.dp_mode,
                       "elapsed_s": round(time.perf_counter() - t0, 2)}
                with history.open("a") as f:
                    f.write(json.dumps(row) + "\n")
        return MetricRecord(out)

    if s.straggler_grace_s > 0:
        grid = QuorumGrid(grid, quorum=s.min_clients, grace_s=s.straggler_grace_s)
    result = make_strategy(s).start(
        grid=grid, initial_arrays=ArrayRecord(exchanged_state(model)), num_rounds=s.rounds, timeout=s.round_timeout_s,
        train_config=ConfigRecord({"local-epochs": s.local_epochs}), evaluate_fn=evaluate_global if tests else None)
    if s.model_out:
        load_exchanged(model, result.arrays.to_torch_state_dict())
        save_hanet(s.model_out, model, federated={"rounds": s.rounds, "local_epochs": s.local_epochs,
                                                  "min_clients": s.min_clients, "dp_mode": s.dp_mode},
                   train_metrics={str(r): dict(m) for r, m in result.train_metrics_clientapp.items()})
