"""What a worker does with one run: build the registry once, run, turn a crash into a row.

Shared by every executor (local processes, the serial loop, Dask workers).

A row's ``status`` says what it is: ``"ok"``; ``"failed"``, a numerical failure the engine
reported (blow-up, negative depth, step budget), which is a result and is stored; or
``"error"``, a run that raised or lost its worker, which is not a result: it is reported but
never stored, and the command exits non-zero.
"""

from __future__ import annotations

from swebench.core.config import RunConfig
from swebench.core.errors import SwebenchError
from swebench.core.result import RunResult
from swebench.runner.status import labelled

ERROR = "error"


def run_one(run_fn, config: RunConfig, resolved: RunConfig, where: str, registry) -> dict:
    if run_fn is None:
        from swebench.runner.run import run as run_fn  # imported late: the engine is heavy
    try:
        with labelled(resolved):  # its status lines say which run they belong to
            return run_fn(config, registry).record()
    except SwebenchError as exc:
        raise type(exc)(f"{where}: {exc}") from exc
    except Exception as exc:
        from swebench.runner.run import blame

        culprit = blame(exc, registry) if registry is not None else ""
        row = error_row(resolved, f"{type(exc).__name__}: {exc}" + (f" (raised by {culprit})" if culprit else ""))
        return with_dimension(row, registry)


def error_row(resolved: RunConfig, exc: BaseException | str) -> dict:
    """The row of a run that did not produce a result (status ``"error"``); its ``dimension``
    is empty until :func:`with_dimension` fills it from the scene."""
    what = exc if isinstance(exc, str) else f"{type(exc).__name__}: {exc}"
    what = " ".join(what.split())  # one line in a table cell
    return RunResult(config=resolved.as_dict(), status=ERROR, reason=f"error: {what}").record()


def with_dimension(row: dict, registry) -> dict:
    """``row`` with its ``dimension`` column filled from its scene when the run left it empty
    (an error row has neither scene nor fields): every row of a table can then be selected
    by dimension. A scene the registry does not know leaves it empty."""
    if row.get("dimension") is None and registry is not None:
        try:
            row["dimension"] = registry.get("scene", row.get("scene")).obj.dimension
        except SwebenchError:
            pass
    return row


def is_error(row: dict) -> bool:
    return row.get("status") == ERROR


_registry = None
_load_error: SwebenchError | None = None
_started = None


def init_worker(plugins: list[str], started=None) -> None:
    """Set up a worker process: its registry, and the shared flags that tell the parent which
    runs had started when a worker died (``started[i] = 1`` as run i begins)."""
    # An initializer that raises breaks the whole pool; keep the error for the first run.
    global _registry, _load_error, _started
    _started = started
    from swebench.core.registry import load_registry

    try:
        _registry = load_registry(plugins=plugins)
    except SwebenchError as exc:
        _load_error = exc


def run_in_worker(run_fn, config, resolved, where, index: int | None = None) -> dict:
    if _started is not None and index is not None:
        _started[index] = 1  # shared memory: visible to the parent even if this process is killed
    if _load_error is not None:
        raise _load_error
    return run_one(run_fn, config, resolved, where, _registry)
