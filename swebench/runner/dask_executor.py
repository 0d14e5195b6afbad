"""Run a study's runs on a Dask distributed cluster (optional extra ``[dask]``).

Workers rebuild the plugin registry from the plugin specs (files or modules) by name, so the
same plugins must be installed, or the same files reachable, on every worker.
"""

from __future__ import annotations

from swebench.core.errors import ConfigError, SwebenchError
from swebench.runner.worker import failed_row, run_one

_registries: dict[tuple[str, ...], object] = {}


def _worker_run(specs: tuple[str, ...], run_fn, config, resolved, where) -> dict:
    """On a worker: the registry for these plugins (built once per worker), then the run."""
    registry = _registries.get(specs)
    if registry is None:
        from swebench.core.registry import load_registry

        registry = _registries[specs] = load_registry(plugins=list(specs))
    try:
        return run_one(run_fn, config, resolved, where, registry)
    except SwebenchError as exc:
        return failed_row(resolved, exc)


def run_on_dask(todo, run_fn, jobs: int, specs, scheduler: str | None, finish) -> None:
    """Submit every run, hand each row to ``finish`` as it completes."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise ConfigError('the dask executor needs Dask: pip install "shallowbench[dask]"') from exc
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        futures = {client.submit(_worker_run, tuple(specs), run_fn, config, full, where, pure=False): (i, full)
                   for i, config, full, where in todo}
        for future in as_completed(futures):
            i, full = futures[future]
            try:
                row = future.result()
            except Exception as exc:  # a lost worker, for instance
                row = failed_row(full, exc)
            finish(i, row)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
