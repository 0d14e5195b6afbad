"""Run a study's configurations: resolve them all, skip stored runs, send the rest to an
executor (local processes, this process, or Dask), store each row as it finishes."""

from __future__ import annotations

import logging
import multiprocessing
import os
import pickle
import signal
import sys
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Callable, Sequence

import pandas as pd

from swebench.core.errors import ConfigError, SwebenchError
from swebench.runner.run import resolve_run
from swebench.runner.store import ResultStore, column_order, describe, run_key
from swebench.runner.study import Study, resolve_runs
from swebench.runner.worker import ERROR, error_row, init_worker, is_error, run_in_worker, run_one, with_dimension

# -- running -------------------------------------------------------------------------------

EXECUTORS = ("processes", "serial", "dask")
LOG = logging.getLogger("swebench.run")


def run_study(study: Study, registry, run_fn: Callable | None = None, jobs: int = 1,
              progress: bool = False, plugins: Sequence[str] | None = None,
              store: ResultStore | None = None, force: bool = False, executor: str = "processes",
              scheduler: str | None = None) -> pd.DataFrame:
    """Run every configuration of ``study``; one row per run, in run order.

    Every configuration is resolved against ``registry`` before the first run, so a bad
    name fails at once; runs that resolve alike are run once. A numerical failure is a result (status ``"failed"``); a run that
    raises (other than a :class:`SwebenchError`) or whose worker dies gets a row with status
    ``"error"``, which is not stored, and the study goes on. The rows are added to
    :data:`OUTCOME`, from which the command line sets its exit code.

    With ``jobs > 1`` the runs go to worker processes, which rebuild the registry from
    ``plugins`` (default: the study's plugin list), since plugin modules loaded from files
    cannot be sent to another process.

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
    if scheduler and executor != "dask":
        raise ConfigError(f"a scheduler ({scheduler!r}) is used only by the dask executor, not by "
                          f"{executor!r}: add --executor dask, or leave out --scheduler")
    runs, resolved, wheres = resolve_runs(study, registry, resolve_run)
    descriptions = [describe(full, registry) for full in resolved] if store is not None else []
    keys = [run_key(d) for d in descriptions]
    rows: list[dict | None] = [None] * len(resolved)
    if store is not None and not force:
        for i, key in enumerate(keys):
            rows[i] = store.load(key, fields=resolved[i].save_fields)
    todo = [(i, runs[i], resolved[i], wheres[i]) for i in range(len(resolved)) if rows[i] is None]
    if len(todo) > 1 and (executor == "processes" or (executor == "dask" and not scheduler)):
        jobs = jobs_within_cores(jobs, max((full.threads for _, _, full, _ in todo), default=1))
    session = None
    if executor == "dask" and todo:
        from swebench.runner import dask_executor

        session = dask_executor.connect(scheduler, jobs, quiet=not progress)  # before the bar: errors stay one line
    bar = _progress(progress, len(resolved), len(resolved) - len(todo))

    def finish(i: int, row: dict) -> None:
        # The label names a run without changing it: a stored row takes the current one.
        row["label"] = resolved[i].label
        with_dimension(row, registry)  # error rows made here, or by a worker that lost its registry
        fields = row.pop("_fields", None)
        rows[i] = row
        if store is not None and not is_error(row):  # an error is no result: never stored
            row["run_key"] = keys[i]
            store.save(keys[i], descriptions[i], row, fields)
        bar.update(row)

    specs = list(study.plugins if plugins is None else plugins)
    try:
        if session is not None:
            dask_executor.run_on_dask(session, todo, run_fn, specs, finish)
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
    df = pd.DataFrame(done, columns=column_order(done))
    OUTCOME.add_rows(df)
    return df


def jobs_within_cores(jobs: int, threads: int, cores: int | None = None) -> int:
    """The number of runs at a time such that threads x jobs <= cores (each run on its own
    ``threads``): ``jobs`` when they fit, otherwise cores // threads (at least 1), with a
    warning, so that threaded runs never oversubscribe the machine silently."""
    cores = cores or os.cpu_count() or 1
    if jobs == 1 or jobs * threads <= cores:
        return jobs
    fitted = max(1, cores // threads)
    LOG.warning("jobs = %d runs of up to threads = %d would start %d threads on %d cores: running %d at a time "
                "(threads x jobs <= cores)", jobs, threads, jobs * threads, cores, fitted)
    return fitted


def _run_parallel(todo, run_fn, jobs, specs, finish) -> None:
    """Run ``todo`` on local worker processes. A worker that dies (killed, out of memory)
    costs only the runs it had started: the pool is rebuilt for the others, and each lost
    run is retried once, alone in its own worker, so that a second loss is surely its own
    and gives it an error row."""
    if run_fn is not None:
        try:
            pickle.dumps(run_fn)
        except Exception:
            raise ConfigError("run_fn must be a module-level function to run with jobs > 1") from None
    queue, lost = list(todo), []
    while queue:
        started, rest = _run_pool(queue, min(jobs, len(queue)), run_fn, specs, finish)
        if not started and len(rest) == len(queue):  # workers die before any run starts
            for i, _, full, _ in rest:
                finish(i, error_row(full, DEAD_POOL))
            rest = []
        queue, lost = rest, lost + started
    while lost:
        started, lost = _run_pool(lost, 1, run_fn, specs, finish)
        for i, _, full, _ in started:
            finish(i, error_row(full, LOST_WORKER))


LOST_WORKER = "its worker process died twice (killed by a signal, or out of memory)"
DEAD_POOL = "the worker processes died before any run started"


def _run_pool(runs, workers, run_fn, specs, finish):
    """Run ``runs`` on a pool of ``workers`` processes until done or the pool breaks.

    Returns the runs a broken pool did not finish: (those that had started, the others)."""
    started = multiprocessing.Array("b", 1 + max(i for i, *_ in runs), lock=False)
    unfinished = []
    with worker_pool(workers, init_worker, (specs, started)) as pool:
        futures = {pool.submit(run_in_worker, run_fn, config, full, where, i): (i, config, full, where)
                   for i, config, full, where in runs}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for future in done:
                run = futures[future]
                if isinstance(future.exception(), BrokenProcessPool):
                    unfinished.append(run)  # a worker died: every unfinished run gets this
                    continue
                try:
                    row = future.result()
                except SwebenchError:
                    raise
                except Exception as exc:  # the run could not be sent or returned, for instance
                    row = error_row(run[2], exc)
                finish(run[0], row)
    return [r for r in unfinished if started[r[0]]], [r for r in unfinished if not started[r[0]]]


@contextmanager
def worker_pool(workers: int, initializer, initargs):
    """A process pool whose workers are stopped at once when the block raises (an error, Ctrl-C,
    SIGTERM): otherwise they would run on, orphaned, after the parent has gone."""
    pool = ProcessPoolExecutor(max_workers=workers, initializer=partial(_start_worker, initializer, initargs))
    try:
        yield pool
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown()


def _start_worker(initializer, initargs) -> None:
    # A forked worker inherits the parent's SIGTERM handler, which unwinds (and a pool worker
    # survives that) instead of dying: the parent's terminate() must end a worker.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    initializer(*initargs)


# -- the outcome of the studies of a command -----------------------------------------------

@dataclass
class Outcome:
    """What the studies run in this process produced, for the command line's exit code:
    run_study returns its rows, the CLI reads this tally."""

    runs: int = 0
    failed: int = 0  # numerical failures: results
    errors: int = 0  # runs that raised or lost their worker: no result
    column: str = "reason"  # where a row says why

    def add(self, runs: int, failed: int = 0, errors: int = 0, column: str = "reason") -> None:
        self.runs, self.failed, self.errors = self.runs + runs, self.failed + failed, self.errors + errors
        self.column = column

    def reset(self) -> None:
        self.runs, self.failed, self.errors, self.column = 0, 0, 0, "reason"

    def add_rows(self, df: pd.DataFrame) -> None:
        status = df["status"] if "status" in df else pd.Series(dtype=object)
        self.add(len(df), int((status == "failed").sum()), int((status == ERROR).sum()))


OUTCOME = Outcome()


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
    # shutdown() forgets the processes, so terminate them first, and wait for them to go.
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.join(timeout=5)


# -- output --------------------------------------------------------------------------------

def write_csv(df: pd.DataFrame, path: str | Path) -> Path:
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        df.to_csv(path, index=False)
    except OSError as exc:
        raise SwebenchError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    return path
