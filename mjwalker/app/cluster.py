"""Where a sweep's runs run: threads on this machine (the default), or a Dask cluster.

Each backend maps :func:`mjwalker.app.sweep.execute` over the runs and yields ``(index, result)``
as each run finishes, in whatever order they finish. Dask (``pip install "mjwalker[cluster]"``)
is reached at ``tcp://HOST:PORT`` (a scheduler you started: ``dask scheduler``, or one of
dask-jobqueue's on SLURM or PBS, or dask-kubernetes'), or started here as ``local:N``, a
LocalCluster of N worker processes on 127.0.0.1. A worker that dies mid-run has its run
rescheduled on another by Dask's scheduler.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor, as_completed
from contextlib import contextmanager
from typing import Any

from mjwalker.core.errors import InvalidArgumentError

Execute = Callable[[dict[str, Any]], dict[str, Any]]
LOCAL = re.compile(r"local:(\d+)")
CONNECT_S = 10  # how long the driver waits for a scheduler


def local_map(execute: Execute, runs: list[dict], threads: int | None = None) -> Iterator[tuple]:
    """The runs on ``threads`` threads (default: one a core): MuJoCo steps with the GIL released."""
    with ThreadPoolExecutor(threads or os.cpu_count() or 1) as pool:
        futures = {pool.submit(execute, run): index for index, run in enumerate(runs)}
        for future in as_completed(futures):
            yield futures[future], future.result()


def dask_map(execute: Execute, runs: list[dict], address: str, keys: list[str]) -> Iterator[tuple]:
    """The runs as tasks on the Dask cluster at ``address``, each named by its run's key."""
    from dask.distributed import as_completed as finished

    with _client(address) as client:
        futures = {
            client.submit(execute, run, key=f"mjwalker-run-{key}", pure=False): index
            for index, (run, key) in enumerate(zip(runs, keys, strict=True))
        }
        for future in finished(futures):
            yield futures[future], future.result()


@contextmanager
def _client(address: str) -> Iterator[Any]:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InvalidArgumentError(
            'a Dask cluster needs Dask: pip install "mjwalker[cluster]"'
        ) from None
    local = LOCAL.fullmatch(address)
    if local:
        workers = int(local.group(1))
        if not 1 <= workers <= 256:
            raise InvalidArgumentError(f"--dask local:N takes 1 to 256 workers, not {workers}")
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        with cluster, Client(cluster) as client:
            yield client
        return
    if not address.startswith(("tcp://", "tls://")):
        raise InvalidArgumentError(
            f"--dask {address!r}: give a scheduler as tcp://HOST:PORT, or local:N to start N "
            "workers here"
        )
    try:
        client = Client(address, timeout=CONNECT_S)
    except OSError as error:
        raise InvalidArgumentError(
            f"no Dask scheduler answers at {address} ({error}): start one (dask scheduler), or "
            "use local:N"
        ) from None
    with client:
        yield client
