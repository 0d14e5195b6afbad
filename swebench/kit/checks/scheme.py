"""The battery of schemes: short runs on a dam break, a lake at rest and a closed box, and
the datum dependence (a measurement)."""

from __future__ import annotations

from typing import Iterator

import numpy as np

from swebench.kit.checks.report import ROUND_OFF, CheckSkipped, Item, Measure
from swebench.kit.checks.runs import _bind, _run, smoke_run

#: The constant the datum check adds to the topography.
DATUM_SHIFT = 0.5


def scheme_battery(entry, registry) -> Iterator[Item]:
    available = entry.properties.get("available", True)
    for scene in ("dam-break", "lake-immersed", "flat-closed"):
        measure = _bind(smoke_run, registry, scene=scene, scheme=entry.name)
        yield Item(f"smoke[{scene}]", True, measure if available else _unavailable(entry))
    datum = _bind(datum_sensitivity, registry, scene="goutal-tf", scheme=entry.name)
    yield Item(f"datum[goutal-tf, s = {DATUM_SHIFT:g}]", False, datum if available else _unavailable(entry))


def _unavailable(entry):
    def skip():
        raise CheckSkipped(f"scheme {entry.name!r} needs the optional package {entry.properties.get('peer')!r}, "
                           "which is not installed")
    return skip


def datum_sensitivity(registry, shift=DATUM_SHIFT, **config) -> Measure:
    """The relative change of the final (h, q), max-norm, when ``shift`` is added to the
    topography (run key ``datum``) on a short transcritical run: the same physical problem,
    so a datum-invariant scheme changes by round-off only. Reported as "invariant" or the
    measured sensitivity."""
    runs = [_run(registry, n=50, t_end=20.0, datum=datum, **config).fields for datum in (0.0, shift)]
    change = max(_relative_change(a, b) for a, b in ((runs[0].h, runs[1].h), (runs[0].q, runs[1].q)))
    invariant = change <= ROUND_OFF
    return Measure("invariant" if invariant else change, invariant, f"<= {ROUND_OFF:g} (relative, max norm)",
                   "" if invariant else f"the results depend on the datum: relative change {change:.2e} at s = {shift:g}")


def _relative_change(before, after) -> float:
    scale = float(np.abs(before).max()) or 1.0
    return float(np.abs(after - before).max()) / scale
