"""`handoverkit federated ...`: toy data, certificates, and bad input ending in one-line errors."""
import argparse

import pytest

from handoverkit.cli.federated_cmd import add_federated_parser
from handoverkit.core.errors import HandoverkitError


def _run(argv):
    parser = argparse.ArgumentParser(prog="handoverkit")
    add_federated_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["federated", *argv])
    return args.func(args)


def test_toy_data_then_bad_folders_fail_before_flower_starts(tmp_path, capsys):
    assert _run(["toy-data", "--out", str(tmp_path / "toy"), "--count", "2", "--test-count", "2"]) == 0
    assert "sites: " in capsys.readouterr().out
    good = str(tmp_path / "toy" / "train" / "A")
    for cmd in ("simulate", "deploy"):
        with pytest.raises(HandoverkitError) as e:
            _run([cmd, "--sites", f"{good},{tmp_path / 'missing'}", "--out", str(tmp_path / "o"), "--rounds", "1"])
        assert "does not exist" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(HandoverkitError, match="rounds and local epochs must be >= 1"):
        _run(["simulate", "--sites", good, "--out", str(tmp_path / "o"), "--rounds", "0"])
    with pytest.raises(HandoverkitError, match="--dp-clip"):
        _run(["simulate", "--sites", good, "--out", str(tmp_path / "o"), "--dp", "server"])
    assert not (tmp_path / "o" / "flower.log").exists()


def test_centralised_train_writes_history_and_model(tmp_path, capsys):
    _run(["toy-data", "--out", str(tmp_path / "toy"), "--count", "3", "--test-count", "2"])
    t = tmp_path / "toy"
    assert _run(["train", "--sites", f"{t}/train/A,{t}/train/B", "--tests", f"{t}/test/mixed", "--out",
                 str(tmp_path / "c"), "--epochs", "2", "--backbone", "micro"]) == 0
    out = capsys.readouterr().out
    assert "epoch   2" in out and (tmp_path / "c" / "hanet.pt.json").is_file()


@pytest.mark.parametrize("backend", ["cryptography", "openssl"])
def test_certs_chain_to_the_ca_and_node_keys_are_openssh(tmp_path, backend):
    from cryptography import x509
    from cryptography.hazmat.primitives.serialization import load_ssh_private_key, load_ssh_public_key

    if backend == "openssl":
        import shutil

        if not (shutil.which("openssl") and shutil.which("ssh-keygen")):
            pytest.skip("openssl or ssh-keygen not installed")
    assert _run(["certs", "--out", str(tmp_path), "--backend", backend]) == 0
    ca = x509.load_pem_x509_certificate((tmp_path / "ca.crt").read_bytes())
    cert = x509.load_pem_x509_certificate((tmp_path / "server.pem").read_bytes())
    cert.verify_directly_issued_by(ca)
    names = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert "localhost" in names.get_values_for_type(x509.DNSName)
    assert [str(ip) for ip in names.get_values_for_type(x509.IPAddress)] == ["127.0.0.1"]
    for i in range(3):
        priv = load_ssh_private_key((tmp_path / f"node_{i}").read_bytes(), None)
        pub = load_ssh_public_key((tmp_path / f"node_{i}.pub").read_bytes())
        assert priv.public_key().public_numbers() == pub.public_numbers() and pub.curve.name == "secp384r1"
