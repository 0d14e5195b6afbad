"""The report of the conformance battery: what a check measured, its outcome, the
table printed by ``swebench check``, and the constants every battery shares."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

G = 9.81
#: Depth at or below which a flux takes a state as dry (as the built-in fluxes do).
DRY = 1e-12
#: The schemes a flux, source or average is paired with, by discretisation.
REFERENCE_SCHEMES = {"particles": "sph-wb", "cells": "hydrostatic-upwind"}
LAKES = ("lake-immersed", "lake-emerged")
#: Relative round-off allowed for conservation and the lake at rest (O(n) sums over 100-200 steps).
ROUND_OFF = 1e-12
JITTERED = {"layout": "jittered", "jitter": 0.3, "seed": 1}

PASSED, FAILED, SKIPPED, NOT_DECLARED = "passed", "failed", "skipped", "not declared"


# -- the report --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Measure:
    """What one check measured: the worst value found, whether it is within the tolerance,
    the tolerance as text, and where the worst case is (or why it failed)."""

    value: float | str
    ok: bool
    tolerance: str
    detail: str = ""


@dataclass(frozen=True)
class Check:
    """One line of the report."""

    name: str
    outcome: str  # passed, failed, skipped or not declared
    measured: float | str
    tolerance: str
    declared: bool
    detail: str = ""

    @property
    def passed(self) -> bool:
        return self.outcome == PASSED


@dataclass
class Report:
    """The battery's result for one plugin. ``ok``: every declared property holds."""

    kind: str
    name: str
    origin: str
    properties: dict = field(default_factory=dict)
    checks: list[Check] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failed

    @property
    def failed(self) -> list[Check]:
        return [c for c in self.checks if c.outcome == FAILED]

    def __getitem__(self, name: str) -> Check:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def format(self) -> str:
        rows = [(c.name, c.outcome, _format_value(c.measured), c.tolerance) for c in self.checks]
        declared = ", ".join(f"{k} = {v}" for k, v in sorted(self.properties.items()))
        lines = [f"{self.kind} {self.name}, from {self.origin}", f"properties: {declared or 'none'}", "",
                 _table(("check", "result", "measured", "tolerance"), rows)]
        notes = [f"  {c.name}: {c.detail}" for c in self.checks if c.detail and not c.passed]
        if notes:
            lines += ["", "notes:", *notes]
        counts = {o: sum(c.outcome == o for c in self.checks) for o in (PASSED, FAILED, NOT_DECLARED, SKIPPED)}
        verdict = "all declared properties hold" if self.ok else \
            "FAILED: " + ", ".join(c.name for c in self.failed)
        lines += ["", f"{len(self.checks)} checks: " + ", ".join(f"{n} {o}" for o, n in counts.items())
                  + f"; {verdict}"]
        return "\n".join(lines)

    __str__ = format


def _format_value(value) -> str:
    if isinstance(value, float):
        return f"{value:.2e}"
    return str(value)


def _table(header, rows) -> str:
    widths = [max([len(h), *(len(r[i]) for r in rows)]) for i, h in enumerate(header)]
    fmt = "  ".join(f"{{:{w}}}" for w in widths)
    lines = [fmt.format(*header), fmt.format(*("-" * w for w in widths))]
    return "\n".join(line.rstrip() for line in lines + [fmt.format(*r) for r in rows])


class CheckFailed(Exception):
    """Raised inside a check when a measurement cannot even be made (a run failed, ...)."""


class CheckSkipped(Exception):
    """Raised inside a check that does not apply (a reference scene or scheme is missing)."""


@dataclass(frozen=True)
class Item:
    """A check to run: its name, whether the property is declared, how to measure it."""

    name: str
    declared: bool
    measure: Callable[[], Measure]
    engine: bool = False


def _evaluate(item: Item) -> Check:
    try:
        m = item.measure()
    except CheckSkipped as exc:
        return Check(item.name, SKIPPED, "", "", item.declared, str(exc))
    except CheckFailed as exc:
        m = Measure("n/a", False, "", str(exc))
    except Exception as exc:  # a plugin that raises fails the check; the battery goes on
        m = Measure("raised", False, "", f"raised {type(exc).__name__}: {exc}")
    if not item.declared:
        # A measurement only; a note only says why it misses the tolerance, when that is known.
        detail = "" if m.ok else m.detail
        return Check(item.name, NOT_DECLARED, m.value, m.tolerance, False, detail)
    return Check(item.name, PASSED if m.ok else FAILED, m.value, m.tolerance, True, m.detail)


# -- helpers -------------------------------------------------------------------------------------

def _worst(values) -> float:
    """The largest value, NaN counting as infinitely bad (so a NaN never passes)."""
    return max((math.inf if math.isnan(v) else v for v in values), default=0.0)


def _at_most(value: float, tol: float, detail: str = "") -> Measure:
    return Measure(value, bool(value <= tol), f"<= {tol:g}", detail)


def _finite_pair(f) -> bool:
    return len(f) == 2 and all(isinstance(v, float) and math.isfinite(v) for v in f)


