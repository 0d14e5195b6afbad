"""The conformance battery as a pytest plugin: a plugin package tests itself in one line.

In the package's tests::

    from swebench.kit.testing import assert_conforms

    def test_myflux():
        assert_conforms("flux", "myflux", plugins=["myflux.py"])

or, with the fixture that this module provides to every pytest run once shallowbench is
installed (entry point ``pytest11``)::

    def test_myflux(swebench_check):
        swebench_check("flux", "myflux")

A failure prints the whole report, with the failed checks named. Only swebench's core is
imported when pytest loads this plugin; the battery is imported at the first check.
"""

from __future__ import annotations

import pytest


def assert_conforms(kind: str, name: str, plugins=(), registry=None):
    """Run ``swebench check KIND NAME``; raise AssertionError with the report if a declared
    property fails. ``plugins``: plugin files or modules to load besides the installed ones;
    ``registry``: an already loaded registry instead. Returns the :class:`~swebench.kit.checks.Report`."""
    __tracebackhide__ = True
    from swebench.kit.checks import check
    from swebench.core.registry import load_registry

    registry = registry if registry is not None else load_registry(plugins=list(plugins))
    report = check(registry, kind, name)
    if not report.ok:
        raise AssertionError(f"{kind} {name!r} does not conform:\n{report.format()}")
    return report


@pytest.fixture
def swebench_check():
    """``swebench_check(kind, name, plugins=[...])``: :func:`assert_conforms`."""
    return assert_conforms
