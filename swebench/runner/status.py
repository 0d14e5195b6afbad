"""Status lines that say which run they belong to.

The engine logs a long run's progress on the ``swebench.run`` logger without knowing the
study around it; runs of a study go through :func:`labelled`, which prefixes each of their
status lines with the run's name, so that lines of parallel runs can be told apart.
"""

from __future__ import annotations

import contextlib
import contextvars
import logging

from swebench.runner.combinations import combination_of

STATUS_LOGGER = "swebench.run"
_current = contextvars.ContextVar("swebench_run_name", default=None)


def run_name(config) -> str:
    """``<label or scheme flux kernel h/dx> <scene> n=<n>``: what a status line is about."""
    values = config.as_dict() if hasattr(config, "as_dict") else dict(config)
    return f"{combination_of(values)} {values.get('scene')} n={values.get('n')}"


@contextlib.contextmanager
def labelled(config):
    """Prefix the status lines logged inside the block with ``[run_name(config)]``."""
    token = _current.set(run_name(config))
    try:
        yield
    finally:
        _current.reset(token)


class _RunNameFilter(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        name = _current.get()
        if name is not None and not getattr(record, "swebench_named", False):
            record.msg, record.args = f"[{name}] {record.getMessage()}", ()
            record.swebench_named = True
        return True


def _install() -> None:
    logger = logging.getLogger(STATUS_LOGGER)
    if not any(isinstance(f, _RunNameFilter) for f in logger.filters):
        logger.addFilter(_RunNameFilter())


_install()
