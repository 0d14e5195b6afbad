"""Run a study's runs on a Dask distributed cluster (optional extra ``[dask]``).

Workers rebuild the plugin registry from the plugin specs (files or modules) by name, so the
same plugins must be installed, or the same files reachable, on every worker.
"""

from __future__ import annotations

import logging

from swebench.core.errors import ConfigError, SwebenchError
from swebench.runner.worker import error_row, run_one

CONNECT_TIMEOUT = 5.0  # seconds: an unreachable scheduler is reported after this long

_registries: dict[tuple[str, ...], object] = {}


def _worker_run(specs: tuple[str, ...], run_fn, config, resolved, where) -> dict:
    """On a worker: the registry for these plugins (built once per worker), then the run."""
    registry = _registries.get(specs)
    if registry is None:
        from swebench.core.registry import load_registry

        registry = _registries[specs] = load_registry(plugins=list(specs))
    # A SwebenchError (a bad plugin, say) reaches the client, which stops the study with it.
    return run_one(run_fn, config, resolved, where, registry)


def connect(scheduler: str | None, jobs: int, quiet: bool = False):
    """A client of the cluster at ``scheduler`` (or of a new local cluster of ``jobs``
    workers), and that cluster; one SwebenchError, within a few seconds, when it cannot be
    reached."""
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:
        raise ConfigError('the dask executor needs Dask: pip install "shallowbench[dask]"') from exc
    if quiet:
        _silence_distributed()
    if scheduler:
        return _connect(Client, scheduler), None
    # No dashboard. Even without one the scheduler serves HTTP (health, metrics), on port 8787
    # when dashboard_address is None, which two studies at once would fight over: any free port.
    cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=":0",
                           scheduler_kwargs={"dashboard": False},
                           silence_logs=logging.ERROR if quiet else logging.WARNING)
    return Client(cluster), cluster


def run_on_dask(session, todo, run_fn, specs, finish) -> None:
    """Submit every run to ``session`` (from :func:`connect`; closed at the end), hand each
    row to ``finish`` as it completes. A run whose worker is lost gets an error row; a lost
    scheduler stops the study with one SwebenchError."""
    from distributed import as_completed

    client, cluster = session
    try:
        futures = {client.submit(_worker_run, tuple(specs), run_fn, config, full, where, pure=False): (i, full)
                   for i, config, full, where in todo}
        done = 0
        for future in as_completed(futures):
            i, full = futures[future]
            try:
                row = future.result()
            except SwebenchError:
                raise
            except Exception as exc:  # a lost worker, for instance
                _check_scheduler(client, exc, done)
                row = error_row(full, exc)
            done += 1
            finish(i, row)
    finally:
        close_session(client, cluster)


def _connect(Client, scheduler: str):
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, ValueError, TypeError) as exc:
        raise SwebenchError(f"cannot connect to the Dask scheduler {scheduler!r} "
                            f"(within {CONNECT_TIMEOUT:g} s): {_first_line(exc)}; "
                            "expected an address such as tcp://host:8786") from None


def _check_scheduler(client, exc: Exception, done: int) -> None:
    """A run that failed because the scheduler went away: the rest of the study is lost too,
    so say so once instead of giving every run an error row."""
    lost = getattr(exc, "reason", "") == "scheduler-connection-lost" or client.status in ("closing", "closed")
    if lost:
        raise SwebenchError(f"lost the connection to the Dask scheduler {client.scheduler.address}; "
                            f"the {done} runs finished before are kept (stored unless --no-store): "
                            "run the command again to resume")


def close_session(client, cluster) -> None:
    """Close the client of :func:`connect`, and its local cluster if it made one."""
    # What distributed logs while closing (tracebacks of its reconnection attempts to a lost
    # scheduler, among others) says nothing about the study: silence it.
    _silence_distributed(logging.CRITICAL)
    try:
        client.close(timeout=CONNECT_TIMEOUT)
    except Exception:  # closing a client whose scheduler is gone: nothing left to save
        pass
    if cluster is not None:
        cluster.close()


def _silence_distributed(level: int = logging.ERROR) -> None:
    """-q: distributed's own log lines go too (its loggers get their levels when it is imported)."""
    names = [name for name in logging.root.manager.loggerDict if name.startswith(("distributed.", "tornado"))]
    for name in ["distributed", *names]:
        logging.getLogger(name).setLevel(level)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]
