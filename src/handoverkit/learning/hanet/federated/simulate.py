"""`flwr run` of the HANet app on the local simulation federation (Ray back end, one SuperNode per
site). Flower exits 0 even when a run fails, so success is judged from what the run wrote: the
history file must hold every round and the log no ServerApp error.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path

from handoverkit.core.errors import ConfigError, HandoverkitError
from handoverkit.learning.hanet.dataset import read_manifest
from handoverkit.learning.hanet.federated.task import APP_DIR

__all__ = ["FederatedRunError", "flower_env", "read_history", "run_config_file", "run_simulation"]


class FederatedRunError(HandoverkitError):
    """A Flower run failed (its log says why) or wrote no complete history."""


def flower_env(flwr_home: Path) -> dict[str, str]:
    """The environment for every Flower process: this venv's executables first, no dependency
    installation at run time (a run fails without it), a private FLWR_HOME."""
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["FLWR_DISABLE_RUNTIME_DEPENDENCY_INSTALLATION"] = "1"
    env["FLWR_HOME"] = str(flwr_home)
    env.setdefault("RAY_DEDUP_LOGS", "0")
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    return json.dumps(str(v))  # a JSON string is a valid TOML basic string


def run_config_file(path: Path, values: Mapping[str, object]) -> Path:
    """A TOML file of run-config overrides (`flwr run --run-config FILE`), so no shell quoting is involved."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{k} = {_toml_value(v)}\n" for k, v in values.items()))
    return path


def check_data_dirs(dirs: Sequence[str | Path], what: str, required: bool = True) -> list[str]:
    if not dirs and required:
        raise ConfigError(f"no {what} folders given")
    for d in dirs:
        read_manifest(d)  # one-line DataFormatError before any Flower process starts
    return [str(Path(d).resolve()) for d in dirs]


def check_counts(rounds: int, local_epochs: int) -> None:
    if rounds < 1 or local_epochs < 1:
        raise ConfigError(f"rounds and local epochs must be >= 1, got {rounds} rounds of {local_epochs} epochs")


def read_history(path: str | Path) -> list[dict]:
    path = Path(path)
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.is_file() else []


def check_run(out: Path, log: Path, rounds: int, n_tests: int) -> list[dict]:
    """Flower's exit code says nothing: the run succeeded if the model was saved and, with test
    folders, every round (0 = the initial model) was evaluated on each."""
    rows = read_history(out / "history.jsonl")
    done = {r["round"] for r in rows}
    complete = len(rows) >= (rounds + 1) * n_tests and (n_tests == 0 or set(range(rounds + 1)) <= done)
    if not complete or not (out / "hanet.pt").is_file():
        errors = [ln.strip() for ln in log.read_text(errors="replace").splitlines() if "ERROR" in ln or "Error" in ln]
        hint = errors[-1] if errors else f"see {log}"
        raise FederatedRunError(f"the Flower run ended with rounds {sorted(done)} of 0..{rounds} in its history: {hint}")
    return rows


def run_simulation(*, sites: Sequence[str | Path], tests: Sequence[str | Path], out: str | Path, rounds: int = 2,
                   local_epochs: int = 1, extra: Mapping[str, object] | None = None, timeout_s: float = 1800.0,
                   quiet: bool = False) -> list[dict]:
    """Federated training of one client per site folder; returns the history rows (round 0 is the
    initial model). Writes OUT/history.jsonl, OUT/hanet.pt (+ .json), OUT/flower.log."""
    check_counts(rounds, local_epochs)
    site_dirs, test_dirs = check_data_dirs(sites, "site"), check_data_dirs(tests, "test", required=False)
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    values: dict[str, object] = {"num-server-rounds": rounds, "local-epochs": local_epochs,
                                 "site-dirs": ",".join(site_dirs), "test-dirs": ",".join(test_dirs),
                                 "history-file": str(out / "history.jsonl"), "model-out": str(out / "hanet.pt"),
                                 "min-clients": len(site_dirs), **(extra or {})}
    rc = run_config_file(out / "run_config.toml", values)
    home = out / ".flwr"
    shutil.rmtree(home, ignore_errors=True)
    log = out / "flower.log"
    fed = f"options.num-supernodes={len(site_dirs)}"
    cmd = ["flwr", "run", str(APP_DIR), "local-sim", "--run-config", str(rc), "--federation-config", fed, "--stream"]
    for stale in ("history.jsonl", "hanet.pt"):
        (out / stale).unlink(missing_ok=True)
    with log.open("w") as f:
        proc = subprocess.Popen(cmd, env=flower_env(home), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        watchdog = threading.Timer(timeout_s, proc.kill)  # the log loop below blocks; this bounds it
        watchdog.start()
        try:
            assert proc.stdout is not None
            for line in proc.stdout:
                f.write(line)
                if not quiet and ("ROUND" in line or "ERROR" in line or "aggregate_train" in line):
                    print(line.rstrip(), flush=True)
            proc.wait(timeout=timeout_s)
        finally:
            watchdog.cancel()
            if proc.poll() is None:
                proc.terminate()
                proc.wait(timeout=30)
    return check_run(out, log, rounds, len(test_dirs))
