"""The sweep's local Dask cluster listens on the loopback interface only.

Every listening socket of this process and its children (scheduler, its HTTP service,
nannies, workers) is read from the operating system while the cluster runs: none is on a
non-loopback address.
"""
from __future__ import annotations

import ipaddress

import pytest

psutil = pytest.importorskip("psutil")
pytest.importorskip("distributed")

from wectune.pipeline.executors import dask_client  # noqa: E402


def _listening(proc) -> list[tuple[str, int]]:
    out = []
    for conn in proc.net_connections(kind="inet"):
        if conn.status == psutil.CONN_LISTEN:
            out.append((conn.laddr.ip, conn.laddr.port))
    return out


def test_local_cluster_binds_to_loopback_only():
    me = psutil.Process()
    before = set(_listening(me))
    with dask_client(None, 1) as client:
        scheduler = client.cluster.scheduler
        http_ports = {s.getsockname()[1]
                      for s in scheduler.http_server._sockets.values()}
        assert http_ports, "the scheduler serves no HTTP"
        procs = [me, *me.children(recursive=True)]
        sockets = [s for p in procs for s in _listening(p)]
    new = [s for s in sockets if s not in before]
    # scheduler, its HTTP service, and at least a worker
    assert len(new) >= 3, new
    assert http_ports <= {port for _, port in new}
    for ip, port in new:
        assert ipaddress.ip_address(ip).is_loopback, f"listening on {ip}:{port}"
