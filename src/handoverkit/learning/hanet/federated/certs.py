"""Key material for a TLS-secured, node-authenticated deployment on loopback: a private CA, a
SuperLink certificate for 127.0.0.1 / localhost signed by it, and one EC key pair per SuperNode in
OpenSSH format (what Flower 1.23 reads: `flower-supernode --auth-supernode-private-key`,
`flwr supernode register PUBLIC_KEY`). Uses the `cryptography` package (a Flower dependency),
else the openssl command line."""
from __future__ import annotations

import datetime as dt
import ipaddress
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from handoverkit.core.errors import ConfigError

__all__ = ["CertPaths", "make_certs"]


@dataclass(frozen=True, kw_only=True)
class CertPaths:
    ca_cert: Path
    server_cert: Path
    server_key: Path
    node_private_keys: tuple[Path, ...]
    node_public_keys: tuple[Path, ...]


def _paths(out: Path, nodes: int) -> CertPaths:
    return CertPaths(ca_cert=out / "ca.crt", server_cert=out / "server.pem", server_key=out / "server.key",
                     node_private_keys=tuple(out / f"node_{i}" for i in range(nodes)),
                     node_public_keys=tuple(out / f"node_{i}.pub" for i in range(nodes)))


def _with_cryptography(p: CertPaths) -> None:
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    now = dt.datetime.now(dt.UTC)

    def name(cn: str) -> x509.Name:
        return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn)])

    def pem_key(key: ec.EllipticCurvePrivateKey) -> bytes:
        return key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                 serialization.NoEncryption())

    ca_key = ec.generate_private_key(ec.SECP384R1())
    ca = (x509.CertificateBuilder().subject_name(name("handoverkit federated CA")).issuer_name(name("handoverkit federated CA"))
          .public_key(ca_key.public_key()).serial_number(x509.random_serial_number())
          .not_valid_before(now - dt.timedelta(minutes=5)).not_valid_after(now + dt.timedelta(days=365))
          .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
          .sign(ca_key, hashes.SHA256()))
    key = ec.generate_private_key(ec.SECP384R1())
    san = x509.SubjectAlternativeName([x509.DNSName("localhost"), x509.IPAddress(ipaddress.ip_address("127.0.0.1"))])
    cert = (x509.CertificateBuilder().subject_name(name("localhost")).issuer_name(ca.subject)
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5)).not_valid_after(now + dt.timedelta(days=365))
            .add_extension(san, critical=False).add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .sign(ca_key, hashes.SHA256()))
    p.ca_cert.write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    p.server_cert.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    p.server_key.write_bytes(pem_key(key))
    for priv, pub in zip(p.node_private_keys, p.node_public_keys):
        k = ec.generate_private_key(ec.SECP384R1())
        priv.write_bytes(k.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.OpenSSH,
                                         serialization.NoEncryption()))
        pub.write_bytes(k.public_key().public_bytes(serialization.Encoding.OpenSSH, serialization.PublicFormat.OpenSSH))


def _with_openssl(p: CertPaths) -> None:
    openssl = shutil.which("openssl")
    if openssl is None:
        raise ConfigError("making certificates needs the python `cryptography` package or the openssl command")

    def run(*args: str) -> None:
        subprocess.run([openssl, *args], check=True, capture_output=True)

    out = p.ca_cert.parent
    run("ecparam", "-name", "secp384r1", "-genkey", "-noout", "-out", str(out / "ca.key"))
    run("req", "-x509", "-new", "-key", str(out / "ca.key"), "-sha256", "-days", "365", "-subj",
        "/CN=handoverkit federated CA", "-out", str(p.ca_cert))
    run("ecparam", "-name", "secp384r1", "-genkey", "-noout", "-out", str(p.server_key))
    run("req", "-new", "-key", str(p.server_key), "-subj", "/CN=localhost", "-out", str(out / "server.csr"))
    (out / "san.ext").write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\n")
    run("x509", "-req", "-in", str(out / "server.csr"), "-CA", str(p.ca_cert), "-CAkey", str(out / "ca.key"),
        "-CAcreateserial", "-days", "365", "-sha256", "-extfile", str(out / "san.ext"), "-out", str(p.server_cert))
    keygen = shutil.which("ssh-keygen")
    if keygen is None:
        raise ConfigError("SuperNode keys (OpenSSH format) need the python `cryptography` package or ssh-keygen")
    for priv in p.node_private_keys:
        subprocess.run([keygen, "-q", "-t", "ecdsa", "-b", "384", "-N", "", "-f", str(priv)], check=True, capture_output=True)


def make_certs(out: str | Path, *, nodes: int = 3, backend: str = "auto") -> CertPaths:
    """Write ca.crt, server.pem, server.key and node_I / node_I.pub (I < nodes) under OUT."""
    if nodes < 1:
        raise ConfigError(f"nodes must be >= 1, got {nodes}")
    if backend not in ("auto", "cryptography", "openssl"):
        raise ConfigError(f"backend {backend!r}; accepted: auto, cryptography, openssl")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = _paths(out, nodes)
    for f in paths.node_private_keys:
        f.unlink(missing_ok=True)  # ssh-keygen will not overwrite
    use_crypto = backend == "cryptography"
    if backend == "auto":
        try:
            import cryptography  # noqa: F401

            use_crypto = True
        except ImportError:
            use_crypto = False
    (_with_cryptography if use_crypto else _with_openssl)(paths)
    for f in (paths.server_key, *paths.node_private_keys):
        f.chmod(0o600)
    return paths
