"""Where a sweep's runs run: threads on this machine (the default), or a Dask cluster.

:func:`backend` gives a map of :func:`mjwalker.app.sweep.execute` over the runs that yields
``(index, result)`` as each run finishes, in whatever order they finish. Dask
(``pip install "mjwalker[cluster]"``) is reached at ``tcp://HOST:PORT``: a scheduler you started
(``dask scheduler``), or one of dask-jobqueue's on SLURM or PBS, or of dask-kubernetes. Or it is
started here as ``local:N``, a LocalCluster of N worker processes on 127.0.0.1. A worker that dies
mid-run has its run rescheduled on another by Dask's scheduler.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor, as_completed
from contextlib import contextmanager
from typing import Any

from mjwalker.core.errors import InvalidArgumentError

Execute = Callable[[dict[str, Any]], dict[str, Any]]
Map = Callable[[Execute, list[dict], list[str]], Iterator[tuple[int, dict[str, Any]]]]
LOCAL = re.compile(r"local:(\d+)")
CONNECT_S = 10  # how long the driver waits for a scheduler


@contextmanager
def backend(dask: str | None = None, threads: int | None = None) -> Iterator[Map]:
    """A map of runs to results: threads here (``threads`` of them, default one a core), or the
    Dask cluster at ``dask``, connected to (or started) on entering."""
    if not dask:
        yield functools.partial(_local_map, threads=threads or os.cpu_count() or 1)
        return
    with _client(dask) as client:
        yield functools.partial(_dask_map, client)


def _local_map(execute: Execute, runs: list[dict], keys: list[str], threads: int) -> Iterator:
    """The runs on threads: MuJoCo steps with the GIL released."""
    with ThreadPoolExecutor(threads) as pool:
        futures = {pool.submit(execute, run): index for index, run in enumerate(runs)}
        for future in as_completed(futures):
            yield futures[future], future.result()


def _dask_map(client: Any, execute: Execute, runs: list[dict], keys: list[str]) -> Iterator:
    """The runs as tasks on the cluster, each named by its run's key."""
    from dask.distributed import as_completed as finished

    futures = {
        client.submit(execute, run, key=f"mjwalker-run-{key}", pure=False): index
        for index, (run, key) in enumerate(zip(runs, keys, strict=True))
    }
    for future in finished(futures):
        yield futures[future], future.result()


def check_address(address: str) -> None:
    """``--dask``'s address, checked before anything starts."""
    local = LOCAL.fullmatch(address)
    if local and not 1 <= int(local.group(1)) <= 256:
        raise InvalidArgumentError(f"--dask local:N takes 1 to 256 workers, not {local.group(1)}")
    if not local and not address.startswith(("tcp://", "tls://")):
        raise InvalidArgumentError(
            f"--dask {address!r}: give a scheduler as tcp://HOST:PORT, or local:N to start N "
            "workers here"
        )


@contextmanager
def _client(address: str) -> Iterator[Any]:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InvalidArgumentError(
            'a Dask cluster needs Dask: pip install "mjwalker[cluster]"'
        ) from None
    check_address(address)
    local = LOCAL.fullmatch(address)
    if local:
        cluster = LocalCluster(
            n_workers=int(local.group(1)),
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        with cluster, Client(cluster) as client:
            yield client
        return
    try:
        client = Client(address, timeout=CONNECT_S)
    except OSError as error:
        raise InvalidArgumentError(
            f"no Dask scheduler answers at {address} ({error}): start one (dask scheduler), or "
            "use local:N"
        ) from None
    with client:
        yield client
