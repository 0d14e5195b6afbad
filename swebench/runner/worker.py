"""What a worker does with one run: build the registry once, run, turn a crash into a row.

Shared by every executor (local processes, the serial loop, Dask workers).
"""

from __future__ import annotations

from swebench.core.config import RunConfig
from swebench.core.errors import SwebenchError
from swebench.core.result import RunResult
from swebench.runner.status import labelled


def run_one(run_fn, config: RunConfig, resolved: RunConfig, where: str, registry) -> dict:
    if run_fn is None:
        from swebench.runner.run import run as run_fn  # imported late: the engine is heavy
    try:
        with labelled(resolved):  # its status lines say which run they belong to
            return run_fn(config, registry).record()
    except SwebenchError as exc:
        raise type(exc)(f"{where}: {exc}") from exc
    except Exception as exc:
        return failed_row(resolved, exc)


def failed_row(resolved: RunConfig, exc: BaseException) -> dict:
    reason = f"error: {type(exc).__name__}: {exc}"
    return RunResult(config=resolved.as_dict(), status="failed", reason=reason).record()


_registry = None
_load_error: SwebenchError | None = None


def init_worker(plugins: list[str]) -> None:
    # An initializer that raises breaks the whole pool; keep the error for the first run.
    global _registry, _load_error
    from swebench.core.registry import load_registry

    try:
        _registry = load_registry(plugins=plugins)
    except SwebenchError as exc:
        _load_error = exc


def run_in_worker(run_fn, config, resolved, where) -> dict:
    if _load_error is not None:
        raise _load_error
    return run_one(run_fn, config, resolved, where, _registry)
