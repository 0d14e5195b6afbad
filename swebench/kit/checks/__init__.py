"""The conformance battery: ``swebench check KIND NAME`` and :func:`check`.

Every registered plugin, built-in or third-party, can be checked against the contract of its
kind. A check measures one property and compares it with a tolerance. Properties every
plugin of a kind must have (a flux is consistent, a kernel is normalised, a scheme runs) are
always *declared*; properties a plugin may or may not claim (``positive=True`` for a flux,
``well_balanced=True`` or ``conservative=True`` for a source or an average) are declared
only when the plugin claims them. An undeclared property is still measured and reported as
"not declared": a measurement, never a failure.

The checks are plain functions returning a :class:`Measure`, so the contract tests in
``tests/`` call the same code (this module is the one place the checks live). They come in
two sorts: pointwise checks of the plugin's function (fast, pure Python) and engine checks
that run a scene with one of the reference schemes. A flux that fails a pointwise contract
check is not run through the engine: its runs would only repeat the failure, slowly.
"""

from __future__ import annotations

import sys
import time
from typing import Callable

from swebench.core.errors import PluginError
from swebench.core.registry import KINDS
from swebench.kit.checks.average import average_battery, pair_average_range
from swebench.kit.checks.flux import *  # noqa: F401,F403 (the flux checks, for the contract tests)
from swebench.kit.checks.flux import flux_battery
from swebench.kit.checks.integrator import integrator_battery
from swebench.kit.checks.kernel import *  # noqa: F401,F403 (the kernel checks, for the contract tests)
from swebench.kit.checks.kernel import kernel_battery
from swebench.kit.checks.operator import operator_battery
from swebench.kit.checks.reconstruction import reconstruction_battery
from swebench.kit.checks.report import (FAILED, NOT_DECLARED, PASSED, SKIPPED, Check, Item, Measure, Report,
                                        _evaluate)
from swebench.kit.checks.scene import scene_battery
from swebench.kit.checks.scheme import scheme_battery
from swebench.kit.checks.source import source_battery

BATTERIES = {"flux": flux_battery, "kernel": kernel_battery, "average": average_battery,
             "source": source_battery, "scene": scene_battery, "scheme": scheme_battery,
             "integrator": integrator_battery,
             "operator": operator_battery, "reconstruction": reconstruction_battery}


def check(registry, kind: str, name: str, progress: Callable[[int, int, Check, float], None] | None = None) -> Report:
    """Run the battery of ``kind`` on the registered plugin ``name``.

    ``progress(i, total, check, seconds)`` is called as each check finishes (the batteries
    that run the engine take a minute: the command line shows them one by one)."""
    if kind not in BATTERIES:
        raise PluginError(f"unknown plugin kind {kind!r}; kinds are: {', '.join(KINDS)}")
    entry = registry.get(kind, name)
    report = Report(kind, name, entry.origin, dict(entry.properties))
    items = list(BATTERIES[kind](entry, registry))
    for i, item in enumerate(items, 1):
        start = time.perf_counter()
        if item.engine and any(c.declared and c.outcome == FAILED for c in report.checks):
            report.checks.append(Check(item.name, SKIPPED, "", "", item.declared,
                                       "not run: a pointwise contract check failed"))
        else:
            report.checks.append(_evaluate(item))
        if progress is not None:
            progress(i, len(items), report.checks[-1], time.perf_counter() - start)
    return report


def print_progress(i: int, total: int, done: Check, seconds: float) -> None:
    """One line on stderr per finished check."""
    width = len(str(total))
    print(f"swebench check: [{i:{width}}/{total}] {done.name}: {done.outcome} ({seconds:.1f} s)",
          file=sys.stderr, flush=True)


# -- command line --------------------------------------------------------------------------------

def configure_parser(p) -> None:
    """The arguments of ``swebench check`` (the CLI adds --plugin itself)."""
    p.add_argument("kind", choices=KINDS, metavar="KIND", help=f"one of {', '.join(KINDS)}")
    p.add_argument("name", metavar="NAME", help="the registered name of the plugin to check")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines (one per check, on stderr)")


def cmd_check(args) -> int:
    """``swebench check KIND NAME``: print the report; 0 if every declared property holds, else 1."""
    from swebench.core.registry import load_registry

    registry = load_registry(plugins=args.plugin)
    try:
        registry.get(args.kind, args.name)
    except PluginError as exc:
        if registry.broken:  # the usual reason a name is missing
            broken = "; ".join(f"{name} from {origin}: {error}" for name, origin, error in registry.broken)
            raise PluginError(f"{exc} (plugins that failed to load: {broken})") from None
        raise
    quiet = getattr(args, "quiet", False)
    report = check(registry, args.kind, args.name, progress=None if quiet else print_progress)
    print(report.format())
    return 0 if report.ok else 1
