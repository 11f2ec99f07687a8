"""`handoverkit federated ...`: HANet (seed 001) trained centrally or federated with Flower.

  toy-data   a tiny synthetic data set (three sites and a test folder) for smoke runs
  train      centralised training on the union of site folders, evaluated on test folders
  simulate   FedAvg over one simulated client per site folder (Flower simulation, Ray back end)
  deploy     the same over a real SuperLink and SuperNodes on 127.0.0.1 (TLS and node auth by default)
  certs      the CA, SuperLink certificate and SuperNode keys the deployment uses

Bad folders or options end as one line, `error: ...` (exit 2), never a traceback.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from handoverkit.core.errors import ConfigError

__all__ = ["add_federated_parser"]


def _folders(value: str) -> list[str]:
    return [v for v in value.split(",") if v]


def _size(value: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in value.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size {value!r}: expected WIDTHxHEIGHT, e.g. 160x120") from None
    return h, w


def _extra(args: argparse.Namespace) -> dict[str, object]:
    extra: dict[str, object] = {"backbone": args.backbone, "depth-only": args.depth_only,
                                "rgb-encoder": args.rgb_encoder, "lr": args.lr,
                                "batch-size": args.batch_size, "seed": args.seed}
    if args.dp != "off":
        if args.dp_clip is None:
            raise ConfigError("--dp server|client needs --dp-clip NORM (and --dp-noise MULTIPLIER)")
        extra.update({"dp-mode": args.dp, "dp-clipping-norm": args.dp_clip, "dp-noise-multiplier": args.dp_noise})
    if args.round_timeout_s is not None:
        extra["round-timeout-s"] = args.round_timeout_s
    if args.min_clients is not None:
        extra["min-clients"] = args.min_clients
    if args.straggler_grace_s is not None:
        extra["straggler-grace-s"] = args.straggler_grace_s
    return extra


def _summary(rows: list[dict], out: str) -> None:
    for r in rows:
        print(f"round {r['round']:3d}  {Path(r['test_set']).name:20s} loss {r['loss']:.4f}  success {r['success']:.3f}")
    print(f"history: {Path(out) / 'history.jsonl'}; model: {Path(out) / 'hanet.pt'} (+ .json)")


def cmd_toy(args: argparse.Namespace) -> int:
    from handoverkit.learning.hanet.toy import make_toy_sites

    made = make_toy_sites(args.out, count=args.count, test_count=args.test_count, size_px=args.size)
    print("sites: " + ",".join(map(str, made["train"])))
    print("tests: " + ",".join(map(str, made["test"])))
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from handoverkit.learning.hanet.federated.simulate import read_history
    from handoverkit.learning.hanet.model import HANetConfig
    from handoverkit.learning.hanet.train import TrainConfig, train_centralised

    path = train_centralised(_folders(args.sites), _folders(args.tests), args.out,
                             model_config=HANetConfig(backbone=args.backbone, depth_only=args.depth_only,
                                                      rgb_encoder=args.rgb_encoder),
                             train_config=TrainConfig(lr=args.lr, batch_size=args.batch_size, epochs=args.epochs,
                                                      seed=args.seed))
    for r in read_history(Path(args.out) / "history.jsonl"):
        print(f"epoch {r['epoch']:3d}  {Path(r['test_set']).name:20s} loss {r['loss']:.4f}  success {r['success']:.3f}")
    print(f"model: {path} (+ .json)")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from handoverkit.learning.hanet.federated.simulate import run_simulation

    rows = run_simulation(sites=_folders(args.sites), tests=_folders(args.tests or ""), out=args.out, rounds=args.rounds,
                          local_epochs=args.epochs, extra=_extra(args))
    _summary(rows, args.out)
    return 0


def cmd_deploy(args: argparse.Namespace) -> int:
    from handoverkit.learning.hanet.federated.deploy import DeployConfig, run_deployment

    config = DeployConfig(sites=tuple(_folders(args.sites)), tests=tuple(_folders(args.tests or "")), out=args.out,
                          rounds=args.rounds, local_epochs=args.epochs, insecure=args.insecure, extra=_extra(args))
    _summary(run_deployment(config), args.out)
    return 0


def cmd_certs(args: argparse.Namespace) -> int:
    from handoverkit.learning.hanet.federated.certs import make_certs

    p = make_certs(args.out, nodes=args.nodes, backend=args.backend)
    print(f"CA {p.ca_cert}; SuperLink certificate {p.server_cert} and key {p.server_key} (127.0.0.1, localhost)")
    print("SuperNode keys (OpenSSH, EC P-384): " + ", ".join(str(k) for k in p.node_private_keys) + " (+ .pub)")
    return 0


def _model_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backbone", default="cpu", help="cpu (the CPU default, 160x120 input), light, resnet101 (the seed's) or micro (tests)")
    p.add_argument("--depth-only", action="store_true", help="the seed's depth-only baseline (no RGB stream)")
    p.add_argument("--rgb-encoder", default="resnet", choices=("resnet", "efficientnet-lite0", "efficientnet-lite0-s16"),
                   help="colour stream: resnet (the backbone's trunk, from scratch; default) or efficientnet-lite0 "
                        "(ImageNet blocks 0-4, stride 8, frozen, and a trained projection; -s16: blocks 0-10, upsampled)")
    p.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate (default 1e-3, the seed's)")
    p.add_argument("--batch-size", type=int, default=5, help="batch size (default 5, the seed's)")
    p.add_argument("--seed", type=int, default=0)


def _fed_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sites", required=True, help="comma-separated site folders (handoverkit-hanet/1), one client each")
    p.add_argument("--tests", help="comma-separated test folders: the global model is evaluated on each every round")
    p.add_argument("--out", required=True, help="output folder: history.jsonl, hanet.pt, logs")
    p.add_argument("--rounds", type=int, default=10, help="FedAvg rounds (default 10; the seed: 10 x 5E or 5 x 10E)")
    p.add_argument("--epochs", type=int, default=5, help="local epochs per round (default 5)")
    p.add_argument("--round-timeout-s", type=float, help="how long a round waits for replies (default 3600)")
    p.add_argument("--min-clients", type=int, help="replies a round needs (default: one per site)")
    p.add_argument("--straggler-grace-s", type=float,
                   help="end a round this long after --min-clients replies instead of waiting for every site until "
                        "the round's timeout (default: wait)")
    p.add_argument("--dp", choices=("off", "server", "client"), default="off",
                   help="differential privacy: fixed clipping on the server or in the clients, plus Gaussian noise")
    p.add_argument("--dp-clip", type=float, help="clipping norm of a client's update (with --dp)")
    p.add_argument("--dp-noise", type=float, default=1.0, help="noise multiplier (with --dp; default 1.0)")
    _model_args(p)


def add_federated_parser(sub: argparse._SubParsersAction) -> None:
    fed = sub.add_parser("federated", help="HANet training, centralised and federated (Flower)").add_subparsers(
        dest="federated_cmd", required=True)
    p = fed.add_parser("toy-data", help="a tiny synthetic HANet data set: three sites and a test folder")
    p.add_argument("--out", required=True)
    p.add_argument("--count", type=int, default=20, help="samples per site (default 20)")
    p.add_argument("--test-count", type=int, default=10)
    p.add_argument("--size", type=_size, default=(24, 32), help="WIDTHxHEIGHT (default 32x24)")
    p.set_defaults(func=cmd_toy)

    p = fed.add_parser("train", help="centralised training on the union of site folders")
    p.add_argument("--sites", required=True, help="comma-separated training folders")
    p.add_argument("--tests", required=True, help="comma-separated test folders")
    p.add_argument("--out", required=True)
    p.add_argument("--epochs", type=int, default=50, help="epochs (default 50, the seed's)")
    _model_args(p)
    p.set_defaults(func=cmd_train)

    p = fed.add_parser("simulate", help="FedAvg in Flower's simulation (Ray), one client per site folder")
    _fed_args(p)
    p.set_defaults(func=cmd_simulate)

    p = fed.add_parser("deploy", help="FedAvg over a real SuperLink and SuperNodes on 127.0.0.1")
    _fed_args(p)
    p.add_argument("--insecure", action="store_true", help="plain gRPC, no TLS and no SuperNode authentication")
    p.set_defaults(func=cmd_deploy)

    p = fed.add_parser("certs", help="private CA, SuperLink certificate (127.0.0.1, localhost) and SuperNode keys")
    p.add_argument("--out", required=True)
    p.add_argument("--nodes", type=int, default=3)
    p.add_argument("--backend", choices=("auto", "cryptography", "openssl"), default="auto")
    p.set_defaults(func=cmd_certs)
