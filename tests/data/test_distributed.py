"""dataset.engine: XFOIL generation on a Dask cluster gives the same raw polars, byte for byte, as the thread pool.

Real XFOIL on the tiny dataset (conf/dataset/tiny.yaml) through aerorom-data's real config: once on the local
thread pool (the default), once on a throwaway two-worker local cluster (engine.address=null), once attached to an
already running cluster by its address (as a team would point at `dask scheduler`).
"""

from __future__ import annotations

import logging
import socket
from pathlib import Path

import distributed
import pytest

from aerorom.apps import data as data_app
from aerorom.config import ConfigError, to_schema
from aerorom.data import xfoil
from aerorom.data.generate import MANIFEST_NAME
from aerorom.data.spec import DatasetConfig, EngineConfig

pytestmark = pytest.mark.xfoil


def raw_files(root: Path) -> dict[str, bytes]:
    raw = root / "data" / "raw" / "tiny"
    return {p.name: p.read_bytes() for p in sorted(raw.iterdir())}


def generate_under(make_cfg, root: Path, *overrides: str) -> dict:
    root.mkdir(exist_ok=True)
    return data_app.main(make_cfg("dataset=tiny", f"paths.root={root}", *overrides))


@pytest.mark.slow
def test_dask_cluster_polars_are_byte_identical_to_the_thread_pool(make_cfg, tmp_path):
    local = generate_under(make_cfg, tmp_path / "local", "dataset.workers=2")
    on_own_cluster = generate_under(make_cfg, tmp_path / "dask", "dataset.engine.kind=dask", "dataset.engine.workers=2")
    assert local["polars_run"] == on_own_cluster["polars_run"] == 4
    reference = raw_files(tmp_path / "local")
    assert len(reference) == 5 and MANIFEST_NAME in reference
    assert raw_files(tmp_path / "dask") == reference  # 4 polars + xfoil_inputs.json, byte for byte

    # attach to a running cluster by address (loopback only): same bytes, and a re-run skips every polar
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        attached = ("dataset.engine.kind=dask", f"dataset.engine.address={address}")
        first = generate_under(make_cfg, tmp_path / "attached", *attached)
        again = generate_under(make_cfg, tmp_path / "attached", *attached)
        with distributed.Client(address) as client:
            served = sum(len(done) for done in client.run(lambda dask_worker: list(dask_worker.data)).values())
    assert first["polars_run"] == 4 and again["polars_run"] == 0 and again["polars_skipped"] == 4
    assert served == 0  # the workers keep no polar: bytes go back to the client, which writes them
    assert raw_files(tmp_path / "attached") == reference


@pytest.mark.slow
def test_dask_engine_reports_failed_polars_like_the_thread_pool(tmp_path, monkeypatch):
    broken = tmp_path / "xfoil"
    broken.write_text("#!/bin/sh\nkill -SEGV $$\n")
    broken.chmod(0o755)
    monkeypatch.setenv("AEROROM_XFOIL", str(broken))  # inherited by the local cluster's worker processes
    from aerorom.data import distributed as engine

    jobs = [
        xfoil.PolarJob("NACA0012", 5e5, (0.0, 2.0), tmp_path / "a.pol", timeout_s=10),
        xfoil.PolarJob("NACA2412", 5e5, (0.0, 2.0), tmp_path / "b.pol", timeout_s=10),
    ]
    with pytest.raises(xfoil.XfoilBatchError, match="2 of 2 XFOIL polars failed") as caught:
        engine.run_polars(jobs, workers=2, progress=False)
    assert [job.airfoil for job, _ in caught.value.failures] == ["NACA0012", "NACA2412"]
    assert all(isinstance(err, xfoil.XfoilCrash) for _, err in caught.value.failures)
    assert not (tmp_path / "a.pol").exists()


@pytest.mark.slow
def test_unreachable_scheduler_is_a_one_line_setup_error(tmp_path):
    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    from aerorom.data import distributed as engine

    job = xfoil.PolarJob("NACA0012", 5e5, (0.0,), tmp_path / "a.pol")
    with pytest.raises(xfoil.XfoilSetupError, match=f"cannot reach the Dask scheduler.*127.0.0.1:{port}"):
        engine.run_polars([job], address=f"tcp://127.0.0.1:{port}", progress=False, timeout_s=2)


def test_engine_config_is_checked():
    assert EngineConfig().kind == "local" and DatasetConfig(airfoils=["NACA0012"], re=[1e6]).engine.address is None
    with pytest.raises(ConfigError, match="dataset.engine.kind must be one of"):
        to_schema({"airfoils": ["NACA0012"], "re": [1e6], "engine": {"kind": "ray"}}, DatasetConfig, "dataset")
    with pytest.raises(ConfigError, match="needs dataset.engine.kind=dask"):
        to_schema(
            {"airfoils": ["NACA0012"], "re": [1e6], "engine": {"address": "tcp://127.0.0.1:8786"}},
            DatasetConfig,
            "dataset",
        )
