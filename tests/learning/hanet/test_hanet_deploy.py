"""Federated HANet over a real loopback deployment: SuperLink and three SuperNodes on 127.0.0.1
with TLS (private CA) and SuperNode authentication; one client dies in the round. (Normal rounds of
three clients are the simulation's test, test_hanet_federated_sim.py: every message here is a
ClientApp process that imports torch and Flower, 4-5 s of CPU each.)"""
import os
from pathlib import Path

import pytest

from handoverkit.learning.hanet.federated.deploy import DeployConfig, run_deployment
from handoverkit.learning.hanet.toy import make_toy_sites

TIMEOUT_S = 60.0  # a round takes 10-15 s here: three ClientApp processes start (torch, Flower)
GRACE_S = 1.0  # how long the round with the dead client waits once the other two have replied


def _processes_mentioning(text: str) -> list[int]:
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if text in Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace"):
                found.append(int(pid))
        except OSError:
            pass
    return found


@pytest.fixture(scope="module")
def deployment(tmp_path_factory):
    """About 25-30 s on the shared 2-core VM (start-up, then the round with the dead client, which
    ends GRACE_S after the other two replies), shared by both tests below."""
    root = tmp_path_factory.mktemp("fed deploy".replace(" ", "_"))
    data = make_toy_sites(root / "data", count=6, test_count=4)
    out = root / "run"
    lines: list[str] = []
    rows = run_deployment(DeployConfig(
        sites=tuple(map(str, data["train"])), tests=tuple(map(str, data["test"])), out=str(out), rounds=1,
        extra={"backbone": "micro", "fault-partition": 2, "fault-round": 1, "round-timeout-s": TIMEOUT_S,
               "min-clients": 2, "straggler-grace-s": GRACE_S}), progress=lines.append)
    return rows, out, lines


@pytest.mark.slow(reason="a real SuperLink, 3 SuperNodes and 3 ClientApp processes: about 25-30 s, shared by the next test")
def test_fedavg_over_tls_with_authenticated_supernodes(deployment):
    rows, out, lines = deployment
    assert [r["round"] for r in rows] == [0, 1]
    assert any("TLS, SuperNode authentication" in ln for ln in lines)
    assert (out / "certs" / "ca.crt").is_file() and (out / "hanet.pt").is_file()
    for i in range(3):
        assert "SuperNode" in (out / "logs" / f"register_{i}.log").read_text()
        node_log = (out / "logs" / f"supernode_{i}.log").read_text()
        assert "insecure" not in node_log.lower()
        assert "Received: train message" in node_log and "Start `flwr-clientapp` process" in node_log  # all three took part
    assert _processes_mentioning(str(out)) == []  # nothing left running


@pytest.mark.slow(reason="the deployment of the test above: deselected alone, it would run it itself")
def test_a_client_dying_mid_round_does_not_stall_the_server(deployment):
    rows, out, lines = deployment
    received = [ln for ln in lines if "aggregate_train: Received" in ln]
    assert len(received) == 1 and "Received 2 results" in received[0]  # the round went on without the dead one
    assert rows[-1]["round"] == 1
    assert rows[-1]["elapsed_s"] - rows[-2]["elapsed_s"] < TIMEOUT_S - 15  # ended by the grace, not the timeout
