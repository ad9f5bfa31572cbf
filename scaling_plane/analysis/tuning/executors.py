"""Where trials are evaluated: a `Map` in this process, over a concurrent.futures executor, or over
a Dask cluster (and connecting to one).
"""

from __future__ import annotations

import socket
from collections.abc import Callable, Iterator

from .errors import TuneError

Map = Callable[[Callable, list[tuple]], Iterator]
"""map(fn, argument tuples) -> results in order, lazily: in-process, Dask or a process pool."""


def serial_map(fn: Callable, tasks: list[tuple]) -> Iterator:
    return (fn(*args) for args in tasks)


def executor_map(executor) -> Map:
    """A Map over a concurrent.futures executor (a process pool, say)."""
    def run(fn, tasks):
        futures = [executor.submit(fn, *args) for args in tasks]
        return (f.result() for f in futures)
    return run


def dask_map(client) -> Map:
    """A Map over a dask.distributed Client (a LocalCluster or a real scheduler)."""
    def run(fn, tasks):
        futures = [client.submit(fn, *args, pure=False) for args in tasks]
        try:
            for f in futures:
                yield f.result()
        finally:
            client.cancel([f for f in futures if not f.done()])
    return run


def connect_dask(scheduler: str | None = None, workers: int = 2, timeout: float = 5.0):
    """A Client on `scheduler` (tcp://HOST:PORT), or on a new LocalCluster of `workers` processes."""
    from dask.distributed import Client, LocalCluster

    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        return Client(cluster)
    host, _, port = scheduler.removeprefix("tcp://").rpartition(":")
    if host and port.isdigit():  # a refused port fails at once here; Client would retry until its timeout
        try:
            socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
        except OSError as exc:
            raise TuneError(f"cannot reach the Dask scheduler at {scheduler}: {exc.strerror or exc}") from None
    try:
        return Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise TuneError(f"cannot reach the Dask scheduler at {scheduler}: {str(exc).splitlines()[0][:200]}") from None


def close_dask(client) -> None:
    """Close the client, and the LocalCluster if connect_dask made one."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()
