"""XFOIL polars on a Dask ``distributed`` cluster: the same jobs and the same bytes as the local thread pool.

:func:`run_polars` has the contract of :func:`aerorom.data.xfoil.run_polars` (every job runs, results in job order,
:class:`~aerorom.data.xfoil.XfoilBatchError` after the rest if any failed), but each polar runs as one task on a
cluster worker. A worker runs XFOIL into a private temporary directory and sends the polar file's bytes back; this
process writes them to the job's ``out_path``. So workers need XFOIL, a C compiler (the FPE shim) and aerorom
installed, but no file system shared with the client, and the raw polars are byte-identical to a local run (XFOIL
is deterministic for the same input).

``address=None`` starts a throwaway local cluster: single-threaded worker processes, the scheduler and workers on
127.0.0.1 only, no dashboard. A real cluster::

    dask scheduler --host 10.0.0.5 --port 8786          # on one machine
    dask worker tcp://10.0.0.5:8786 --nthreads 1        # on each worker machine (one XFOIL per thread)
    aerorom-data dataset=paper dataset.engine.kind=dask dataset.engine.address=tcp://10.0.0.5:8786
"""

from __future__ import annotations

import dataclasses
import logging
import os
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from aerorom.data import xfoil
from aerorom.io import atomic_path


def _run_on_worker(job: xfoil.PolarJob) -> tuple[xfoil.PolarResult, bytes]:
    """One polar on a worker: XFOIL into a private directory, the polar file's bytes returned (run by Dask)."""
    with tempfile.TemporaryDirectory(prefix="aerorom-dask-") as work:
        local = dataclasses.replace(job, out_path=Path(work) / job.out_path.name)
        result = xfoil._timed_run(local)
        return result, result.path.read_bytes()


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise xfoil.XfoilSetupError(
            "dataset.engine.kind=dask needs Dask's distributed scheduler: pip install 'aerorom[cluster]' "
            "(or pip install distributed)"
        ) from None
    return distributed


@contextmanager
def dask_client(address: str | None, workers: int, timeout_s: float = 30.0) -> Iterator[Any]:
    """A ``distributed.Client`` on the scheduler at ``address``, or on a local cluster of ``workers`` processes."""
    dd = _distributed()
    if address is not None:
        try:
            client = dd.Client(address, timeout=timeout_s)
        except OSError as exc:
            raise xfoil.XfoilSetupError(
                f"cannot reach the Dask scheduler at dataset.engine.address={address!r} within {timeout_s:g} s: {exc}"
            ) from None
        with client:
            yield client
        return
    with (
        dd.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            scheduler_port=0,
            dashboard_address="127.0.0.1:0",  # its HTTP routes always start: loopback, any free port
            worker_dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        dd.Client(cluster, timeout=timeout_s) as client,
    ):
        yield client


def run_polars(
    jobs: Iterable[xfoil.PolarJob],
    address: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    timeout_s: float = 30.0,
) -> list[xfoil.PolarResult]:
    """Run polars as tasks on a Dask cluster (see the module doc); same contract as :func:`xfoil.run_polars`."""
    as_completed = _distributed().as_completed
    jobs = list(jobs)
    if not jobs:
        return []
    n_local = max(1, min(workers or os.cpu_count() or 1, len(jobs)))

    def finish(job: xfoil.PolarJob, value: tuple[xfoil.PolarResult, bytes]) -> xfoil.PolarResult:
        remote, data = value
        with atomic_path(job.out_path) as tmp:
            Path(tmp).write_bytes(data)
        return xfoil.PolarResult(job, dataclasses.replace(remote.run, path=job.out_path), remote.seconds)

    with (
        dask_client(address, n_local, timeout_s) as client,
        tqdm(total=len(jobs), desc="XFOIL polars (dask)", unit="polar", disable=not progress) as bar,
    ):
        # pure=False: a re-run of the same job is a new task, not a cached result of the scheduler's
        futures = {client.submit(_run_on_worker, job, pure=False): job for job in jobs}
        return xfoil.gather(jobs, futures, as_completed(futures), bar, finish)
