"""A sweep on a cluster that needs a certificate: with the certificates the sweep runs; without
them the connection is refused with a message saying what is needed, and nothing is written."""

from __future__ import annotations

import datetime
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from conftest import DATA, cli, free_port, stop_all, wait_for_port

x509 = pytest.importorskip("cryptography.x509", reason="cryptography (a dev dependency) makes the test certificates")


def _certificates(folder: Path) -> dict[str, Path]:
    """A self-signed CA and a certificate for 127.0.0.1 signed by it, as PEM files."""
    import ipaddress

    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    now = datetime.datetime.now(datetime.UTC)
    ca_key, key = ec.generate_private_key(ec.SECP256R1()), ec.generate_private_key(ec.SECP256R1())
    ca_name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "swarm-mj test CA")])
    ca = (
        x509.CertificateBuilder()
        .subject_name(ca_name)
        .issuer_name(ca_name)
        .public_key(ca_key.public_key())
        .serial_number(1)
        .not_valid_before(now - datetime.timedelta(days=1))
        .not_valid_after(now + datetime.timedelta(days=2))
        .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
        .sign(ca_key, hashes.SHA256())
    )
    cert = (
        x509.CertificateBuilder()
        .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "127.0.0.1")]))
        .issuer_name(ca_name)
        .public_key(key.public_key())
        .serial_number(2)
        .not_valid_before(now - datetime.timedelta(days=1))
        .not_valid_after(now + datetime.timedelta(days=2))
        .add_extension(
            x509.SubjectAlternativeName([x509.IPAddress(ipaddress.ip_address("127.0.0.1")), x509.DNSName("localhost")]),
            critical=False,
        )
        .sign(ca_key, hashes.SHA256())
    )
    files = {"ca": folder / "ca.pem", "cert": folder / "cert.pem", "key": folder / "key.pem"}
    files["ca"].write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    files["cert"].write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    files["key"].write_bytes(
        key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption())
    )
    return files


def test_a_tls_cluster_needs_its_certificates(tmp_path, capsys):
    pem = _certificates(tmp_path)
    tls = ["--tls-ca-file", str(pem["ca"]), "--tls-cert", str(pem["cert"]), "--tls-key", str(pem["key"])]
    port = free_port()
    address = f"tls://127.0.0.1:{port}"
    dask = str(Path(sys.executable).parent / "dask")
    procs = [
        subprocess.Popen(
            [
                dask,
                "scheduler",
                "--protocol",
                "tls",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--no-dashboard",
                *tls,
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        wait_for_port(port, "the scheduler")
        procs.append(
            subprocess.Popen(
                [dask, "worker", address, "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1", *tls],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        refused = tmp_path / "refused"
        assert cli("sweep", DATA / "tiny_sweep.toml", "--out", refused, "--scheduler", address, "--quiet") == 2
        err = capsys.readouterr().err
        assert f"cannot connect to the scheduler {address}" in err and "--tls-ca-file" in err, err
        assert not refused.exists()
        out = tmp_path / "secure"
        assert cli("sweep", DATA / "tiny_sweep.toml", "--out", out, "--scheduler", address, "--quiet", *tls) == 0
        table = pd.read_parquet(out / "runs.parquet")
        assert len(table) == 4 and (table.status == "ok").all(), table.error.tolist()
    finally:
        stop_all(procs)


def test_an_incomplete_set_of_certificates_exits_2(tmp_path, capsys):
    pem = _certificates(tmp_path)
    assert cli("sweep", DATA / "tiny_sweep.toml", "--out", tmp_path / "o", "--tls-cert", pem["cert"]) == 2
    assert "--tls-ca-file is needed too" in capsys.readouterr().err
