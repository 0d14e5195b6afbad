"""Run a study's configurations: resolve them all, skip stored runs, send the rest to an
executor (local processes, this process, or Dask), store each row as it finishes."""

from __future__ import annotations

import pickle
import sys
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Callable, Sequence

import pandas as pd

from swebench.core.errors import ConfigError, SwebenchError
from swebench.runner.store import ResultStore, column_order, describe, run_key
from swebench.runner.study import Study, resolve_runs
from swebench.runner.worker import failed_row, init_worker, run_in_worker, run_one

# -- running -------------------------------------------------------------------------------

EXECUTORS = ("processes", "serial", "dask")


def run_study(study: Study, registry, run_fn: Callable | None = None, jobs: int = 1,
              progress: bool = False, plugins: Sequence[str] | None = None,
              store: ResultStore | None = None, force: bool = False, executor: str = "processes",
              scheduler: str | None = None) -> pd.DataFrame:
    """Run every configuration of ``study``; one row per run, in run order.

    Every configuration is resolved against ``registry`` before the first run, so a bad
    name fails at once; runs that resolve alike are run once. A run that raises (other
    than a :class:`SwebenchError`) becomes a failed row and the study goes on. With ``jobs > 1`` the runs go to worker processes,
    which rebuild the registry from ``plugins`` (default: the study's plugin list), since
    plugin modules loaded from files cannot be sent to another process.

    With a ``store``, a run whose result is stored (and passes its check, with its fields if
    they are asked for) is not run again (unless ``force``), and every finished run is
    stored as soon as it ends: an interrupted study loses only the runs in flight. A store
    that cannot be written is said once; the study goes on and returns every row.

    ``executor`` is ``"processes"`` (local worker processes, ``jobs`` of them), ``"serial"``
    or ``"dask"`` (a Dask distributed cluster at ``scheduler``, or a local cluster of
    ``jobs`` workers when no address is given; workers load the same plugins by name).
    """
    if not isinstance(jobs, int) or jobs < 1:
        raise ConfigError(f"jobs = {jobs!r}: the number of parallel jobs must be a positive integer")
    if executor not in EXECUTORS:
        raise ConfigError(f"executor {executor!r} is unknown; allowed: {', '.join(EXECUTORS)}")
    runs, resolved, wheres = resolve_runs(study, registry)
    descriptions = [describe(full, registry) for full in resolved] if store is not None else []
    keys = [run_key(d) for d in descriptions]
    rows: list[dict | None] = [None] * len(resolved)
    if store is not None and not force:
        for i, key in enumerate(keys):
            rows[i] = store.load(key, fields=resolved[i].save_fields)
    todo = [(i, runs[i], resolved[i], wheres[i]) for i in range(len(resolved)) if rows[i] is None]
    bar = _progress(progress, len(resolved), len(resolved) - len(todo))

    def finish(i: int, row: dict) -> None:
        # The label names a run without changing it: a stored row takes the current one.
        row["label"] = resolved[i].label
        fields = row.pop("_fields", None)
        rows[i] = row
        if store is not None and not str(row.get("reason", "")).startswith("error:"):
            row["run_key"] = keys[i]
            store.save(keys[i], descriptions[i], row, fields)
        bar.update(row)

    specs = list(study.plugins if plugins is None else plugins)
    try:
        if executor == "dask" and todo:
            from swebench.runner.dask_executor import run_on_dask

            run_on_dask(todo, run_fn, jobs, specs, scheduler, finish)
        elif executor == "serial" or jobs == 1 or len(todo) <= 1:
            for i, config, full, where in todo:
                finish(i, run_one(run_fn, config, full, where, registry))
        else:
            _run_parallel(todo, run_fn, jobs, specs, finish)
    finally:
        bar.close()
    for i, row in enumerate(rows):
        if row is not None and store is not None:
            row.setdefault("run_key", keys[i])
            row["label"] = resolved[i].label
    done = [row for row in rows if row is not None]
    return pd.DataFrame(done, columns=column_order(done))


def _run_parallel(todo, run_fn, jobs, specs, finish) -> None:
    if run_fn is not None:
        try:
            pickle.dumps(run_fn)
        except Exception:
            raise ConfigError("run_fn must be a module-level function to run with jobs > 1") from None
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(todo)), initializer=init_worker, initargs=(specs,))
    try:
        futures = {pool.submit(run_in_worker, run_fn, config, full, where): (i, full)
                   for i, config, full, where in todo}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for future in done:
                i, full = futures[future]
                try:
                    row = future.result()
                except SwebenchError:
                    raise
                except Exception as exc:  # a crashed worker process, for instance
                    row = failed_row(full, exc)
                finish(i, row)
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown()


class _Progress:
    """A tqdm bar over the runs of a study on stderr, or nothing."""

    def __init__(self, total: int, done: int):
        from tqdm import tqdm

        self.bar = tqdm(total=total, initial=done, unit="run", file=sys.stderr, dynamic_ncols=True,
                        desc="runs")
        self.failed = 0

    def update(self, row: dict) -> None:
        if row.get("status") != "ok":
            self.failed += 1
            self.bar.set_postfix(failed=self.failed)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


class _Silent:
    def update(self, row: dict) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(enabled: bool, total: int, done: int):
    return _Progress(total, done) if enabled else _Silent()


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stop at once: otherwise an interrupted study waits for the running runs to end."""
    # The executor has no public way to do this before Python 3.14 (terminate_workers);
    # shutdown() forgets the processes, so terminate them first.
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


# -- output --------------------------------------------------------------------------------

def write_csv(df: pd.DataFrame, path: str | Path) -> Path:
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        df.to_csv(path, index=False)
    except OSError as exc:
        raise SwebenchError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    return path
