"""A real Flower deployment on loopback: one `flower-superlink` and one `flower-supernode` per site on
127.0.0.1 with distinct ports, the HANet app started with `flwr run` against the SuperLink, and
everything stopped afterwards (also on Ctrl-C or a failure: each process runs in its own process
group, which is ended with the ClientApp / ServerApp subprocesses it spawned).

TLS by default (a private CA from certs.make_certs) and SuperNode authentication (each node's
public key registered with `flwr supernode register` before the node connects).
"""
from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet.federated.certs import CertPaths, make_certs
from handoverkit.learning.hanet.federated.simulate import (
    FederatedRunError,
    check_counts,
    check_data_dirs,
    check_run,
    flower_env,
    run_config_file,
)
from handoverkit.learning.hanet.federated.task import APP_DIR

__all__ = ["DeployConfig", "run_deployment"]


@dataclass(frozen=True, kw_only=True)
class DeployConfig:
    sites: tuple[str, ...]
    out: str
    tests: tuple[str, ...] = ()
    rounds: int = 2
    local_epochs: int = 1
    insecure: bool = False  # plain gRPC without TLS and without node authentication
    extra: Mapping[str, object] = field(default_factory=dict)  # more run-config overrides
    start_timeout_s: float = 60.0
    run_timeout_s: float = 1800.0


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _wait_port(port: int, proc: subprocess.Popen, timeout_s: float, log: Path) -> None:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if proc.poll() is not None:
            raise FederatedRunError(f"{log.stem} exited with {proc.returncode} while starting; see {log}")
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise FederatedRunError(f"nothing listens on 127.0.0.1:{port} after {timeout_s:.0f} s; see {log}")


class _Processes:
    """Started processes, each in its own session; stop() ends their groups, politely, then by force."""

    def __init__(self, env: dict[str, str], logs: Path) -> None:
        self.env, self.logs, self.procs = env, logs, []  # type: ignore[var-annotated]
        self._files: list[IO[str]] = []

    def start(self, name: str, cmd: list[str]) -> subprocess.Popen:
        f = (self.logs / f"{name}.log").open("w")
        self._files.append(f)
        proc = subprocess.Popen(cmd, env=self.env, stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
        self.procs.append(proc)
        return proc

    def stop(self) -> None:
        for sig, wait_s in ((signal.SIGTERM, 10.0), (signal.SIGKILL, 5.0)):
            for p in self.procs:
                if p.poll() is None or sig == signal.SIGKILL:
                    try:
                        os.killpg(p.pid, sig)  # the group also holds the flwr-serverapp / flwr-clientapp children
                    except ProcessLookupError:
                        pass
            t_end = time.monotonic() + wait_s
            for p in self.procs:
                try:
                    p.wait(timeout=max(0.1, t_end - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        for f in self._files:
            f.close()


def _app_with_federation(out: Path, control_port: int, certs: CertPaths | None) -> Path:
    app = out / "app"
    app.mkdir(parents=True, exist_ok=True)
    text = (APP_DIR / "pyproject.toml").read_text()
    tls = "insecure = true\n" if certs is None else f'root-certificates = "{certs.ca_cert}"\n'
    text += f'\n[tool.flwr.federations.loopback]\naddress = "127.0.0.1:{control_port}"\n{tls}'
    (app / "pyproject.toml").write_text(text)
    shutil.copy(APP_DIR / "README.md", app / "README.md")  # a FAB needs a file besides pyproject.toml
    return app


def _register_keys(keys: Sequence[Path], app: Path, env: dict[str, str], logs: Path, timeout_s: float) -> None:
    """Register every SuperNode's public key with the SuperLink, the `flwr` calls side by side (each
    is a CLI start, about 1.5 s of imports)."""
    calls = [subprocess.Popen(["flwr", "supernode", "register", str(pub), str(app), "loopback"], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) for pub in keys]
    failed = []
    for i, call in enumerate(calls):
        try:
            text, _ = call.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            call.kill()
            text, _ = call.communicate()
            text += f"\n(no answer in {timeout_s:.0f} s)"
        (logs / f"register_{i}.log").write_text(text)
        if call.returncode != 0 or "rror" in text:
            failed.append(i)
    if failed:
        raise FederatedRunError(f"registering SuperNode {failed[0]}'s key failed; see {logs / f'register_{failed[0]}.log'}")


def run_deployment(config: DeployConfig, progress: Callable[[str], None] = print) -> list[dict]:
    """Run the federated training over a loopback deployment; returns the history rows."""
    check_counts(config.rounds, config.local_epochs)
    sites = check_data_dirs(config.sites, "site")
    tests = check_data_dirs(config.tests, "test", required=False)
    for d in sites:
        if any(c in d for c in ' "\'='):
            raise ConfigError(f"site folder {d!r}: --node-config cannot carry spaces, quotes or '='; move or link it")
    out = Path(config.out).resolve()
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    certs = None if config.insecure else make_certs(out / "certs", nodes=len(sites))
    fleet, serverappio, control, *clientappio = _free_ports(3 + len(sites))
    app = _app_with_federation(out, control, certs)
    values: dict[str, object] = {"num-server-rounds": config.rounds, "local-epochs": config.local_epochs,
                                 "test-dirs": ",".join(tests), "history-file": str(out / "history.jsonl"),
                                 "model-out": str(out / "hanet.pt"), "min-clients": len(sites), **config.extra}
    rc = run_config_file(out / "run_config.toml", values)
    for stale in ("history.jsonl", "hanet.pt"):
        (out / stale).unlink(missing_ok=True)
    env = flower_env(out / "flwr" / "cli")
    procs = _Processes(env, logs)
    try:
        link_cmd = ["flower-superlink", "--flwr-dir", str(out / "flwr" / "superlink"),
                    "--fleet-api-address", f"127.0.0.1:{fleet}", "--serverappio-api-address", f"127.0.0.1:{serverappio}",
                    "--control-api-address", f"127.0.0.1:{control}"]
        link_cmd += ["--insecure"] if certs is None else [
            "--ssl-ca-certfile", str(certs.ca_cert), "--ssl-certfile", str(certs.server_cert),
            "--ssl-keyfile", str(certs.server_key), "--enable-supernode-auth"]
        link = procs.start("superlink", link_cmd)
        _wait_port(control, link, config.start_timeout_s, logs / "superlink.log")
        _wait_port(fleet, link, config.start_timeout_s, logs / "superlink.log")
        progress(f"superlink up: fleet 127.0.0.1:{fleet}, control 127.0.0.1:{control} "
                 f"({'insecure' if certs is None else 'TLS, SuperNode authentication'})")
        if certs is not None:
            _register_keys(certs.node_public_keys, app, env, logs, config.start_timeout_s)
        for i, site in enumerate(sites):
            cmd = ["flower-supernode", "--superlink", f"127.0.0.1:{fleet}", "--clientappio-api-address", f"127.0.0.1:{clientappio[i]}",
                   "--node-config", f'partition-id={i} num-partitions={len(sites)} data-dir="{site}"']
            cmd += ["--insecure"] if certs is None else [
                "--root-certificates", str(certs.ca_cert), "--auth-supernode-private-key", str(certs.node_private_keys[i])]
            procs.start(f"supernode_{i}", cmd)
        progress(f"{len(sites)} supernodes started: " + ", ".join(f"{i}={Path(s).name}" for i, s in enumerate(sites)))
        run_log = logs / "flwr_run.log"
        with run_log.open("w") as f:
            runner = subprocess.Popen(["flwr", "run", str(app), "loopback", "--run-config", str(rc), "--stream"], env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
            procs.procs.append(runner)
            assert runner.stdout is not None
            t_end = time.monotonic() + config.run_timeout_s
            for line in runner.stdout:
                f.write(line)
                if "ROUND" in line or "aggregate_train" in line or "ERROR" in line or "failures" in line:
                    progress(line.rstrip())
                if time.monotonic() > t_end:
                    raise FederatedRunError(f"the run took longer than {config.run_timeout_s:.0f} s; see {run_log}")
            runner.wait()
        return check_run(out, run_log, config.rounds, len(tests))
    finally:
        procs.stop()
        progress("stopped superlink and supernodes")
